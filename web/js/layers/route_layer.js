// The planner's route (state.route, map frame) as a polyline from the robot to the goal, and
// the point the controller steers to (state.target: the carrot on the route, or a waypoint)
// as a ring with a line from the robot.
import { colors } from '../colors.js';

export const routeLayer = {
  name: 'route',
  draw(ctx, view, model) {
    const route = model.state?.route;
    if (!Array.isArray(route) || route.length < 2) return;
    view.applyScreenTo(ctx);
    ctx.strokeStyle = colors.route;
    ctx.lineWidth = 2.5;
    ctx.lineJoin = 'round';
    ctx.beginPath();
    for (const [i, p] of route.entries()) {
      const s = view.worldToScreen(p[0], p[1]);
      if (i === 0) ctx.moveTo(s.x, s.y);
      else ctx.lineTo(s.x, s.y);
    }
    ctx.stroke();
    ctx.fillStyle = colors.route;
    for (const p of route) {
      const s = view.worldToScreen(p[0], p[1]);
      ctx.fillRect(s.x - 2, s.y - 2, 4, 4);
    }
    const target = model.state?.target;
    const pose = model.state?.pose;
    if (target && Number.isFinite(target.x) && Number.isFinite(target.y)) {
      const t = view.worldToScreen(target.x, target.y);
      if (pose && Number.isFinite(pose.x)) {
        const r = view.worldToScreen(pose.x, pose.y);
        ctx.setLineDash([4, 4]);
        ctx.lineWidth = 1.5;
        ctx.beginPath();
        ctx.moveTo(r.x, r.y);
        ctx.lineTo(t.x, t.y);
        ctx.stroke();
        ctx.setLineDash([]);
      }
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.arc(t.x, t.y, target.carrot ? 6 : 4, 0, 2 * Math.PI);
      ctx.stroke();
    }
  },
};
