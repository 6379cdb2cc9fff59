// The obstacle circles the QP constrains against this cycle (state.obstacles: [x, y, radius, vx, vy]
// in map), with an arrow to where a moving row will be in 1 s (its tracked velocity as the QP used it).
import { colors } from '../colors.js';

export const obstaclesLayer = {
  name: 'obstacles',
  draw(ctx, view, model) {
    const obstacles = model.state?.obstacles;
    if (!Array.isArray(obstacles) || obstacles.length === 0) return;
    view.applyScreenTo(ctx);
    ctx.strokeStyle = colors.obstacle;
    ctx.fillStyle = 'rgba(251, 146, 60, 0.25)';
    ctx.lineWidth = 1.5;
    for (const o of obstacles) {
      if (!Array.isArray(o) || !o.every(Number.isFinite)) continue;
      const s = view.worldToScreen(o[0], o[1]);
      const r = Math.max(2, o[2] * view.scale);
      ctx.beginPath();
      ctx.arc(s.x, s.y, r, 0, 2 * Math.PI);
      ctx.fill();
      ctx.stroke();
      const vx = o.length >= 5 ? o[3] : 0;
      const vy = o.length >= 5 ? o[4] : 0;
      if (Math.hypot(vx, vy) > 1e-3) drawArrow(ctx, s, view.worldToScreen(o[0] + vx, o[1] + vy));
    }
  },
};

/// A line from `from` to `to` (screen px) with a small head at `to`.
function drawArrow(ctx, from, to) {
  const angle = Math.atan2(to.y - from.y, to.x - from.x);
  const head = 6;
  ctx.beginPath();
  ctx.moveTo(from.x, from.y);
  ctx.lineTo(to.x, to.y);
  ctx.lineTo(to.x - head * Math.cos(angle - 0.5), to.y - head * Math.sin(angle - 0.5));
  ctx.moveTo(to.x, to.y);
  ctx.lineTo(to.x - head * Math.cos(angle + 0.5), to.y - head * Math.sin(angle + 0.5));
  ctx.stroke();
}
