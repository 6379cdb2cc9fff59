// Recorded Foxglove messages (the topics of server/recording/foxglove_schemas.hpp) back into
// the UI's own "state" message (docs/api.md), so a replay is drawn by exactly the layers and
// panels that draw the live robot. Pure: no DOM, no sockets (tests/web/unit.test.mjs).
//
// The recorder writes one frame's topics in a fixed order (/scan when new, /tf, /robot_pose,
// /goal while set, /scene, /controller), so /controller closes a frame: push() returns the
// assembled state then, and null for the other topics.

/** Yaw [rad] of a foxglove.Quaternion (rotation about z). */
export function yawOf(q) {
  if (!q) return 0;
  return Math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
}

/** Nanoseconds of a foxglove time {sec, nsec} (a Number: enough for display and seeking). */
export function nsOf(t) {
  return t ? t.sec * 1e9 + t.nsec : 0;
}

const poseOf = (p) => ({ x: p.position.x, y: p.position.y, yaw: yawOf(p.orientation) });

/** Obstacle rows [x, y, radius, vx, vy] from the scene's "obstacles" entity. */
export function obstaclesOf(entity) {
  if (!entity) return [];
  const arrows = entity.arrows ?? [];
  return (entity.cylinders ?? []).map((c) => {
    const { x, y } = c.pose.position;
    const a = arrows.find((w) => Math.abs(w.pose.position.x - x) < 1e-6 && Math.abs(w.pose.position.y - y) < 1e-6);
    const yaw = a ? yawOf(a.pose.orientation) : 0;
    const speed = a ? a.shaft_length : 0;
    return [x, y, c.size.x / 2, speed * Math.cos(yaw), speed * Math.sin(yaw)];
  });
}

/** Person tracks {id, x, y, vx, vy} from the scene's "person/<id>" entities. */
export function peopleOf(entities) {
  return (entities ?? []).filter((e) => typeof e.id === 'string' && e.id.startsWith('person/')).map((e) => {
    const c = e.cylinders?.[0];
    const a = e.arrows?.[0];
    const yaw = a ? yawOf(a.pose.orientation) : 0;
    const speed = a ? a.shaft_length : 0;
    return { id: e.id.slice(7), x: c?.pose.position.x ?? NaN, y: c?.pose.position.y ?? NaN, vx: speed * Math.cos(yaw), vy: speed * Math.sin(yaw) };
  });
}

/** Composes planar poses: a ∘ b. */
function compose(a, b) {
  const c = Math.cos(a.yaw), s = Math.sin(a.yaw);
  return { x: a.x + c * b.x - s * b.y, y: a.y + s * b.x + c * b.y, yaw: a.yaw + b.yaw };
}

export class FrameAssembler {
  #startNs;
  #scanSeq = 0;
  #pending = {};
  #laserMount = { x: 0, y: 0, yaw: 0 };
  #robotRadius = NaN;

  /** startNs: the recording's first time stamp (state.t counts from it) [ns]. */
  constructor(startNs = 0) {
    this.#startNs = startNs;
  }

  /** Forgets the frame being assembled (after a seek). */
  reset() {
    this.#pending = {};
  }

  /** One decoded message; returns a complete state on /controller, else null. */
  push(topic, body) {
    const p = this.#pending;
    switch (topic) {
      case '/scan':
        p.scan = body;
        return null;
      case '/tf':
        for (const t of body.transforms ?? []) {
          if (t.parent_frame_id === 'base_link' && t.child_frame_id === 'laser') {
            this.#laserMount = { x: t.translation.x, y: t.translation.y, yaw: yawOf(t.rotation) };
          }
        }
        return null;
      case '/robot_pose':
        p.pose = poseOf(body.pose);
        return null;
      case '/goal':
        p.goal = poseOf(body.pose);
        return null;
      case '/scene':
        p.scene = body;
        return null;
      case '/controller':
        return this.#frame(body);
      default:
        return null;
    }
  }

  #frame(c) {
    const p = this.#pending;
    this.#pending = {};
    const entities = p.scene?.entities ?? [];
    const byId = (id) => entities.find((e) => e.id === id);
    const ring = byId('robot')?.lines?.[0]?.points?.[0];
    if (ring) this.#robotRadius = Math.hypot(ring.x, ring.y);
    const route = (byId('route')?.lines?.[0]?.points ?? []).map((q) => [q.x, q.y]);
    const pose = p.pose ?? { x: NaN, y: NaN, yaw: 0 };
    const state = {
      type: 'state',
      seq: c.seq,
      t: (nsOf(c.timestamp) - this.#startNs) / 1e9,
      pose,
      velocity: { v: c.v, omega: c.omega },
      command: { v: c.cmd_v, omega: c.cmd_omega },
      nav: c.nav,
      mode: c.mode,
      qp: { status: c.qp_status, solve_us: c.qp_solve_us },
      control_status: c.control_status,
      V1: c.V1,
      min_clearance: c.clearance,
      z_safe: c.z_safe,
      robot_radius: this.#robotRadius,
      obstacles: obstaclesOf(byId('obstacles')),
      people: peopleOf(entities),
      goal: p.goal ?? null,
      route,
      mission: { index: 0, count: 0 },
      estop: { engaged: Boolean(c.estop), reason: '' },
      fault: null,
      progress: null,
      loop: { period_ms: NaN, overruns: c.overruns, last_cycle_ms: c.cycle_ms },
      replay: true,
    };
    if (p.scan) {
      // A beam without a return is recorded as 0; the UI's state sends it as null.
      state.scan = {
        seq: ++this.#scanSeq,
        angle_min: p.scan.start_angle,
        angle_increment: p.scan.ranges.length > 1 ? (p.scan.end_angle - p.scan.start_angle) / (p.scan.ranges.length - 1) : 0,
        range_max: Infinity,
        ranges: p.scan.ranges.map((r) => (r > 0 ? r : null)),
        pose: compose(pose, this.#laserMount),
      };
    }
    return state;
  }
}

/** The UI's log level of a foxglove.Log level (2 info, 3 warning, 4 error). */
export function logLevelOf(level) {
  return level >= 4 ? 'error' : level === 3 ? 'warn' : 'info';
}
