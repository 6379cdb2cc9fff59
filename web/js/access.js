// Who this page is and what it may do right now: the signed-in principal, the control lease from
// the newest hello/state, and for every control the reason it is disabled ('' = allowed). The
// reasons mirror the server's access table (server/security/roles.cpp, docs/security.md) so a
// control is disabled *before* the operator tries; the server stays the only authority and still
// refuses anything this mirror gets wrong. Pure logic (no DOM), unit-tested under node.

/** Roles as the server names them. */
export const Role = Object.freeze({ viewer: 'viewer', operator: 'operator', tuner: 'tuner' });

/** Ops that start or enable motion: operator role and the lease (a free lease is taken by the command). */
const DRIVE_OPS = new Set(['goal', 'mission', 'resume', 'set_initial_pose', 'release', 'set_pose_estimate', 'global_localization', 'teleop']);
const STOP_OPS = new Set(['cancel', 'pause']);
const TUNE_OPS = new Set(['set_params', 'load_map']);

/** Parses the server's role text ("operator,tuner") into a Set; "unauthenticated"/"none" give none. */
export function parseRoles(text) {
  const known = new Set(Object.values(Role));
  return new Set(String(text ?? '').split(',').map((r) => r.trim()).filter((r) => known.has(r)));
}

export class AccessState {
  authRequired = false;
  session = null; // this page's session id (hello.session)
  name = null; // principal name once known ("local" without a token file)
  roles = new Set();
  control = null; // the server's "control" object (holder, session, expires_in, offer_to, request_from, operators, ...)
  connected = false;

  /** From a hello: a new session; without a token file the session's role is final. */
  onHello(hello) {
    this.connected = true;
    this.authRequired = hello?.auth_required === true;
    this.session = typeof hello?.session === 'string' ? hello.session : null;
    this.roles = this.authRequired ? new Set() : parseRoles(hello?.role);
    this.name = this.authRequired ? null : 'local';
    this.control = objectOrNull(hello?.control);
  }

  /** From the auth ack: {name, roles}. */
  onAuth(result) {
    this.name = typeof result?.name === 'string' ? result.name : null;
    this.roles = parseRoles(result?.roles);
    if (result?.control) this.control = objectOrNull(result.control);
  }

  onControl(control) {
    this.control = objectOrNull(control);
  }

  onDisconnect() {
    this.connected = false;
  }

  get signedIn() {
    return this.connected && (!this.authRequired || this.name !== null);
  }

  has(role) {
    return this.roles.has(role);
  }

  /** Name of the lease holder, or null when the lease is free. */
  get holder() {
    return typeof this.control?.holder === 'string' ? this.control.holder : null;
  }

  /** True if this page's session holds the lease. */
  get inControl() {
    return this.session !== null && this.control?.session === this.session;
  }

  /** True if someone else (another session, maybe the same person in another tab) holds it. */
  get otherInControl() {
    return this.holder !== null && !this.inControl;
  }

  /** A handover offer addressed to this session. */
  get offeredToMe() {
    return this.session !== null && this.control?.offer_to === this.session;
  }

  /** This session's own open request for control. */
  get requestedByMe() {
    return this.session !== null && this.control?.request_from === this.session;
  }

  /** The open request made to this session (it holds the lease), or null: {session, name, expiresIn}. */
  get requestToMe() {
    const c = this.control;
    if (!this.inControl || typeof c?.request_from !== 'string') return null;
    return { session: c.request_from, name: String(c.request_name ?? c.request_from), expiresIn: c.request_expires_in };
  }

  /** Other operator sessions the holder may hand over to: [{session, name}]. */
  get handoverTargets() {
    const list = Array.isArray(this.control?.operators) ? this.control.operators : [];
    return list.filter((o) => o && typeof o.session === 'string' && o.session !== this.session)
      .map((o) => ({ session: o.session, name: String(o.name ?? o.session) }));
  }

  /** The holder's name with "(you)" / "(you, another tab)" so the operator sees who drives. */
  holderText() {
    if (this.holder === null) return 'nobody';
    if (this.inControl) return `${this.holder} (you)`;
    if (this.name !== null && this.holder === this.name && this.name !== 'local') return `${this.holder} (you, in another tab)`;
    if (this.name === 'local') return `another tab (session ${this.control.session})`;
    return this.holder;
  }

  /** Why `op` is not possible now; '' if it is. Ops are API op names plus the lease ops. */
  why(op) {
    if (!this.connected) return 'not connected to the server';
    if (op === 'estop') return '';
    if (!this.signedIn) return 'sign in first: this server requires a token';
    const who = this.name ?? 'this session';
    const lacks = (role) => `${who} lacks the ${role} role`;
    if (DRIVE_OPS.has(op)) {
      if (!this.has(Role.operator)) return `${op === 'release' ? 'releasing the stop' : opText(op)} needs the operator role; ${lacks(Role.operator)}`;
      if (this.otherInControl) return `${this.holderText()} is in control: ask for a handover first`;
      return '';
    }
    if (STOP_OPS.has(op)) return this.has(Role.operator) ? '' : `${op} needs the operator role; ${lacks(Role.operator)}`;
    if (TUNE_OPS.has(op)) {
      if (!this.has(Role.tuner)) return `changing parameters needs the tuner role; ${lacks(Role.tuner)}`;
      if (this.otherInControl) return `${this.holderText()} is driving: parameters can change only while nobody else is in control`;
      return '';
    }
    switch (op) {
      case 'lease_acquire':
        if (!this.has(Role.operator)) return `taking control needs the operator role; ${lacks(Role.operator)}`;
        if (this.otherInControl) return `${this.holderText()} is in control: request a handover instead`;
        return this.inControl ? 'you are in control already' : '';
      case 'lease_request':
        if (!this.has(Role.operator)) return `requesting control needs the operator role; ${lacks(Role.operator)}`;
        if (!this.otherInControl) return this.inControl ? 'you are in control already' : 'nobody is in control: take it';
        return '';
      case 'record_start':
      case 'record_stop':
        // Writes files on the robot's disk, never moves it: the operator role, no lease.
        return this.has(Role.operator) ? '' : `recording needs the operator role; ${lacks(Role.operator)}`;
      case 'lease_release':
      case 'lease_handover':
        if (!this.has(Role.operator)) return `${op === 'lease_release' ? 'releasing' : 'handing over'} control needs the operator role; ${lacks(Role.operator)}`;
        if (this.inControl) return '';
        return this.holder === null ? 'nobody is in control' : `only the session in control (${this.holderText()}) can do this`;
      default:
        return '';
    }
  }
}

function opText(op) {
  return { goal: 'sending a goal', mission: 'sending a mission', resume: 'resuming', set_initial_pose: 'setting the initial pose', set_pose_estimate: 'setting a pose estimate', global_localization: 'starting global localization', teleop: 'driving by hand' }[op] ?? op;
}

function objectOrNull(v) {
  return v !== null && typeof v === 'object' ? v : null;
}
