// The access panel, the "who / control" chips and the control prompt: sign-in with a token, who
// this page is, who holds the control lease (always visible in the top bar), take / release /
// request / hand over control, and the questions the lease asks an operator (another operator
// asks you for control; control is offered to you). Rendering only: AccessState decides what is
// allowed and why, `act(op, fields, describe)` sends a command and reports refusals.

const $ = (id) => document.getElementById(id);
const secs = (v) => (Number.isFinite(v) ? `${v.toFixed(1)} s` : '?');

/** Enables or disables a control and says why in its tooltip (disabled controls are never hidden). */
export function gate(el, why, title) {
  // Called on every state frame: touch the DOM only when something changed.
  if (el.dataset.why === why && el.dataset.gateTitle === title) return;
  el.disabled = why !== '';
  el.title = why !== '' ? `${title}: ${why}` : title;
  el.dataset.why = why;
  el.dataset.gateTitle = title;
}

export class ControlPanel {
  #access;
  #act;
  #signIn;
  #signOut;

  /**
   * @param access AccessState
   * @param handlers {act(op, fields, describe) -> Promise, signIn(token) -> Promise<string|''>, signOut()}
   */
  constructor(access, { act, signIn, signOut }) {
    this.#access = access;
    this.#act = act;
    this.#signIn = signIn;
    this.#signOut = signOut;
    $('signin-form').addEventListener('submit', (e) => {
      e.preventDefault();
      this.#submitToken();
    });
    $('signout-btn').addEventListener('click', () => this.#signOut());
    $('take-btn').addEventListener('click', () => this.#act('lease_acquire', {}, 'you took control'));
    $('release-control-btn').addEventListener('click', () => this.#act('lease_release', {}, 'you released control: the robot is paused'));
    $('request-btn').addEventListener('click', () => {
      if (this.#access.requestedByMe) this.#act('lease_decline', {}, 'request for control withdrawn');
      else this.#act('lease_request', {}, `asked ${this.#access.holder} for control`);
    });
    $('handover-btn').addEventListener('click', () => {
      const to = $('handover-target').value;
      const name = $('handover-target').selectedOptions[0]?.textContent ?? to;
      if (to) this.#act('lease_handover', { to }, `control offered to ${name}`);
    });
    $('prompt-yes').addEventListener('click', () => this.#answer(true));
    $('prompt-no').addEventListener('click', () => this.#answer(false));
  }

  async #submitToken() {
    const input = $('token-input');
    const token = input.value.trim();
    const msg = $('signin-msg');
    if (!token) {
      msg.dataset.level = 'error';
      msg.textContent = 'enter the token you were given (safenav-token prints it once)';
      return;
    }
    msg.dataset.level = '';
    msg.textContent = 'signing in…';
    const refusal = await this.#signIn(token);
    if (refusal) {
      msg.dataset.level = 'error';
      msg.textContent = `sign-in refused: ${refusal}`;
      input.select();
    } else {
      msg.textContent = '';
      input.value = '';
    }
  }

  #answer(yes) {
    const a = this.#access;
    const request = a.requestToMe;
    if (a.offeredToMe) {
      this.#act(yes ? 'lease_accept' : 'lease_decline', {}, yes ? 'you accepted control' : 'control offer declined');
    } else if (request) {
      if (yes) this.#act('lease_handover', { to: request.session }, `control handed over to ${request.name}`);
      else this.#act('lease_decline', {}, `you keep control; ${request.name}'s request declined`);
    }
  }

  /** Shows the sign-in refusal the server gave for a stored token (e.g. after a restart with new tokens). */
  showSignInError(text) {
    $('signin-msg').dataset.level = 'error';
    $('signin-msg').textContent = text;
  }

  /** Redraws everything from the AccessState; cheap, called on every state frame. */
  render() {
    const a = this.#access;
    const c = a.control;
    const needToken = a.connected && a.authRequired && !a.signedIn;
    $('signin-form').hidden = !needToken;
    $('signout-btn').hidden = !(a.authRequired && a.signedIn);

    const roles = [...a.roles].join(', ') || 'no role';
    const who = !a.connected ? 'not connected' : needToken ? 'not signed in (you may only stop the robot)' : `${a.name} · ${roles}`;
    setText($('who'), who);
    chip($('who-chip'), !a.connected ? 'you: –' : needToken ? 'not signed in' : `${a.name} · ${roles}`,
      !a.connected ? 'idle' : needToken ? 'warn' : 'ok', 'who this page is signed in as, and the roles the server granted');

    // The lease holder: always in the top bar, whatever the page's role.
    const holder = a.holderText();
    const expires = c?.expires_in;
    const timeout = c?.timeout_s;
    // The server renews the holder on every message and stream read: a falling countdown means
    // the holder's link went quiet; at zero the lease expires and the robot pauses.
    const silent = Number.isFinite(expires) && Number.isFinite(timeout) && expires < timeout - 1.0;
    const holderLevel = a.holder === null ? 'idle' : a.inControl ? 'active' : silent ? 'warn' : 'ok';
    // A stranger is not told who operates the robot (the server leaves "control" out).
    const known = a.connected && a.control !== null;
    chip($('control-chip'), !known ? 'control: –' : a.holder === null ? 'control: free' : `control: ${holder}`, known ? holderLevel : 'idle',
      known ? 'who holds the control lease (one operator drives at a time)' : 'sign in to see who holds control');
    setText($('control-holder'), !known ? (needToken ? 'sign in to see who is driving' : '–') : a.holder === null ? 'free: nobody is driving' : holder);
    let lease = '–';
    if (a.holder !== null && Number.isFinite(expires)) {
      lease = silent ? `holder silent: expires in ${secs(expires)} (robot then pauses)` : `live · lapses ${secs(timeout)} after the holder goes silent`;
    } else if (known && a.holder === null) {
      lease = 'an operator may take control (a goal takes it too)';
    }
    setText($('control-lease'), lease);
    $('control-lease').dataset.level = silent ? 'warn' : '';

    gate($('take-btn'), a.why('lease_acquire'), 'Take control of the robot');
    gate($('release-control-btn'), a.why('lease_release'), 'Give control up (the robot pauses: nobody is driving)');
    $('request-btn').textContent = a.requestedByMe ? 'Withdraw request' : 'Request control';
    gate($('request-btn'), a.requestedByMe ? '' : a.why('lease_request'), a.requestedByMe
      ? `Withdraw your request to ${a.holder}` : 'Ask the operator in control to hand it over to you');
    this.#renderHandover();
    this.#renderPrompt();
  }

  #renderHandover() {
    const a = this.#access;
    const select = $('handover-target');
    const targets = a.handoverTargets;
    const key = targets.map((t) => `${t.session}:${t.name}`).join('|');
    if (select.dataset.key !== key) {
      const keep = select.value;
      select.replaceChildren(...targets.map((t) => {
        const o = document.createElement('option');
        o.value = t.session;
        o.textContent = `${t.name} (${t.session})`;
        return o;
      }));
      if (targets.some((t) => t.session === keep)) select.value = keep;
      select.dataset.key = key;
    }
    const why = a.why('lease_handover') || (targets.length ? '' : 'no other operator is connected');
    gate(select, why, 'Operator to offer control to');
    gate($('handover-btn'), why, 'Offer control to this operator; they must accept before it passes');
    // The server lists at most a few targets (the list rides in every state frame).
    const unlisted = (Number.isFinite(a.control?.operators_total) ? a.control.operators_total : 0)
      - (Array.isArray(a.control?.operators) ? a.control.operators.length : 0);
    const offerTo = a.control?.offer_to;
    setText($('handover-status'), a.inControl && typeof offerTo === 'string'
      ? `offered to ${a.control.offer_to_name ?? offerTo}: waiting for them to accept (${secs(a.control.offer_expires_in)} left)`
      : a.inControl && unlisted > 0 ? `${unlisted} more operator session(s) not listed: they can request control` : '');
  }

  #renderPrompt() {
    const a = this.#access;
    const c = a.control;
    const prompt = $('control-prompt');
    const request = a.requestToMe;
    let text = '';
    let yes = '';
    let no = '';
    if (a.offeredToMe) {
      text = `${a.holder} offers you control of the robot (${secs(c.offer_expires_in)} left to answer)`;
      yes = 'Accept control';
      no = 'Decline';
    } else if (request) {
      text = `${request.name} (${request.session}) asks for control of the robot (${secs(request.expiresIn)} left)`;
      yes = `Hand over to ${request.name}`;
      no = 'Keep control';
    } else if (a.requestedByMe) {
      text = `you asked ${a.holder} for control: waiting for an answer (${secs(c.request_expires_in)} left)`;
    }
    prompt.hidden = text === '';
    prompt.dataset.kind = a.offeredToMe ? 'offer' : request ? 'request' : 'waiting';
    setText($('prompt-text'), text);
    for (const [id, label] of [['prompt-yes', yes], ['prompt-no', no]]) {
      const b = $(id);
      b.hidden = label === '';
      setText(b, label);
    }
  }
}

function setText(el, text) {
  if (el.textContent !== text) el.textContent = text;
}

function chip(el, text, level, title) {
  setText(el, text);
  if (el.dataset.level !== level) el.dataset.level = level;
  if (el.title !== title) el.title = title;
}
