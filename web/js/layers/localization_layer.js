// The localization's uncertainty at the robot: the 2-sigma ellipse of its position covariance
// (state.localization.covariance, map frame), in the covariance colour; dashed when the pose is
// not trusted (converging or lost). Nothing is drawn with localization off.
import { colors } from '../colors.js';

/** Semi-axes [m] and angle [rad] of the k-sigma ellipse of [[xx, xy], [xy, yy]]. */
export function covarianceEllipse(c, k = 2) {
  const xx = Number(c?.xx), xy = Number(c?.xy), yy = Number(c?.yy);
  if (![xx, xy, yy].every(Number.isFinite)) return null;
  const mean = (xx + yy) / 2;
  const d = Math.sqrt(((xx - yy) / 2) ** 2 + xy * xy);
  const l1 = Math.max(mean + d, 0), l2 = Math.max(mean - d, 0);
  return { a: k * Math.sqrt(l1), b: k * Math.sqrt(l2), angle: 0.5 * Math.atan2(2 * xy, xx - yy) };
}

export const localizationLayer = {
  name: 'localization',
  draw(ctx, view, model) {
    const st = model.state;
    const loc = st?.localization;
    const pose = st?.pose;
    if (!loc || loc.state === 'off' || !pose || ![pose.x, pose.y].every(Number.isFinite)) return;
    const e = covarianceEllipse(loc.covariance);
    if (!e) return;
    const s = view.worldToScreen(pose.x, pose.y);
    // At least a few pixels, so a tight estimate still shows (and is found by the tests).
    const minPx = 6;
    view.applyScreenTo(ctx);
    ctx.save();
    ctx.strokeStyle = colors.covariance;
    ctx.lineWidth = 2;
    if (loc.state !== 'ok') ctx.setLineDash([6, 4]);
    ctx.beginPath();
    // Screen y points down: the map-frame angle turns the other way.
    ctx.ellipse(s.x, s.y, Math.max(minPx, e.a * view.scale), Math.max(minPx, e.b * view.scale), -e.angle, 0, 2 * Math.PI);
    ctx.stroke();
    ctx.restore();
  },
};
