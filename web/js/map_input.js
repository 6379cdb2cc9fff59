// Pointer and keyboard input on the map. Goal tool (default): click = goal heading from the robot
// toward the point, click-and-drag = goal with the dragged heading, shift = mission waypoint
// instead. Pose tool: same gestures set the initial pose. Pan tool: left-drag pans. In every tool
// right/middle-drag pans and the wheel zooms about the cursor. Zone tool: left button is the zone
// editor's (zones_panel.js). Escape cancels a gesture.

const DRAG_THRESHOLD_PX = 6; // less movement than this is a click, not a heading drag

/**
 * @param canvas the top (input) canvas
 * @param handlers {onPose(kind, pose), onPreview(pose|null), onCursor(world|null), getReferencePose(kind)}
 */
export class MapInput {
  tool = 'goal';
  #canvas;
  #view;
  #h;
  #gesture = null; // {kind: 'pan'|'pose', poseKind: 'goal'|'waypoint'|'pose', pointerId, start, last: {sx, sy}, dragging}

  #touches = new Map(); // touch pointerId -> {sx, sy}: two of them pinch-zoom and pan

  constructor(canvas, view, handlers) {
    this.#canvas = canvas;
    this.#view = view;
    this.#h = handlers;
    canvas.addEventListener('pointerdown', (e) => this.#down(e));
    canvas.addEventListener('pointermove', (e) => this.#move(e));
    canvas.addEventListener('pointerup', (e) => this.#up(e));
    canvas.addEventListener('pointercancel', (e) => {
      this.#touches.delete(e.pointerId);
      this.cancel();
    });
    canvas.addEventListener('pointerleave', () => this.#h.onCursor(null));
    canvas.addEventListener('contextmenu', (e) => e.preventDefault());
    canvas.addEventListener('wheel', (e) => this.#wheel(e), { passive: false });
  }

  /** Aborts the gesture in progress (nothing is sent). */
  cancel() {
    if (this.#gesture?.kind === 'pose') this.#h.onPreview(null);
    this.#gesture = null;
    this.#canvas.parentElement.classList.remove('panning');
  }

  #local(e) {
    const r = this.#canvas.getBoundingClientRect();
    return { sx: e.clientX - r.left, sy: e.clientY - r.top };
  }

  #down(e) {
    const p = this.#local(e);
    if (e.pointerType === 'touch') {
      this.#touches.set(e.pointerId, p);
      if (this.#touches.size === 2) {
        // A second finger: whatever the first one started is dropped (no goal is sent), and
        // the two fingers zoom about their midpoint and pan with it.
        e.preventDefault();
        this.#canvas.setPointerCapture(e.pointerId);
        if (this.#gesture?.kind === 'pose') this.#h.onPreview(null);
        this.#gesture = { kind: 'pinch', ids: [...this.#touches.keys()], last: this.#pinch() };
        return;
      }
      if (this.#touches.size > 2) return;
    }
    if (this.#gesture) return;
    // Zone tool: the left button draws zones (zones_panel.js); the others still pan.
    if (this.tool === 'zone' && e.button === 0) return;
    const pan = e.button === 1 || e.button === 2 || (e.button === 0 && this.tool === 'pan');
    if (!pan && e.button !== 0) return;
    e.preventDefault();
    this.#canvas.setPointerCapture(e.pointerId);
    const poseKind = this.tool === 'pose' || this.tool === 'estimate' ? this.tool : e.shiftKey ? 'waypoint' : 'goal';
    this.#gesture = { kind: pan ? 'pan' : 'pose', poseKind, pointerId: e.pointerId, start: p, last: p, dragging: false };
    if (pan) this.#canvas.parentElement.classList.add('panning');
  }

  /** Midpoint and distance of the two touches. */
  #pinch() {
    const [a, b] = [...this.#touches.values()];
    return { sx: (a.sx + b.sx) / 2, sy: (a.sy + b.sy) / 2, d: Math.max(1, Math.hypot(a.sx - b.sx, a.sy - b.sy)) };
  }

  #move(e) {
    const p = this.#local(e);
    if (this.#touches.has(e.pointerId)) this.#touches.set(e.pointerId, p);
    const g = this.#gesture;
    if (g?.kind === 'pinch') {
      if (!g.ids.includes(e.pointerId) || this.#touches.size !== 2) return;
      const now = this.#pinch();
      this.#view.panBy(now.sx - g.last.sx, now.sy - g.last.sy);
      this.#view.zoomAt(now.sx, now.sy, now.d / g.last.d);
      g.last = now;
      return;
    }
    this.#h.onCursor(this.#view.screenToWorld(p.sx, p.sy));
    if (!g || e.pointerId !== g.pointerId) return;
    if (g.kind === 'pan') {
      this.#view.panBy(p.sx - g.last.sx, p.sy - g.last.sy);
      g.last = p;
      return;
    }
    g.last = p;
    if (!g.dragging && Math.hypot(p.sx - g.start.sx, p.sy - g.start.sy) >= DRAG_THRESHOLD_PX) g.dragging = true;
    if (g.dragging) this.#h.onPreview(this.#poseOf(g));
  }

  #up(e) {
    this.#touches.delete(e.pointerId);
    const g = this.#gesture;
    if (g?.kind === 'pinch') {
      if (!g.ids.includes(e.pointerId)) return;
      // One finger left: it pans (it never sets a goal after a pinch).
      const [id, last] = [...this.#touches.entries()][0] ?? [];
      this.#gesture = id === undefined ? null : { kind: 'pan', pointerId: id, start: last, last, dragging: true };
      return;
    }
    if (!g || e.pointerId !== g.pointerId) return;
    this.#gesture = null;
    this.#canvas.parentElement.classList.remove('panning');
    if (g.kind !== 'pose') return;
    g.last = this.#local(e);
    this.#h.onPreview(null);
    this.#h.onPose(g.poseKind, this.#poseOf(g));
  }

  /** The gesture's pose: position where it started; yaw dragged, else facing away from the robot. */
  #poseOf(g) {
    const at = this.#view.screenToWorld(g.start.sx, g.start.sy);
    let yaw;
    if (g.dragging) {
      yaw = this.#view.screenVectorToYaw(g.last.sx - g.start.sx, g.last.sy - g.start.sy);
    } else {
      const from = this.#h.getReferencePose(g.poseKind);
      yaw = from && Math.hypot(at.x - from.x, at.y - from.y) > 1e-6 ? Math.atan2(at.y - from.y, at.x - from.x) : (from?.yaw ?? 0);
    }
    return { x: at.x, y: at.y, yaw, kind: g.poseKind };
  }

  #wheel(e) {
    e.preventDefault();
    const p = this.#local(e);
    // deltaMode 1 = lines (Firefox); ~1.15x per notch either way.
    const delta = e.deltaMode === 1 ? e.deltaY * 33 : e.deltaY;
    this.#view.zoomAt(p.sx, p.sy, Math.exp(-delta * 0.0015));
  }
}
