// Layer colours, named once. Tests find the z_safe ring and the robot by these exact colours,
// so each is used by one layer only.
export const colors = Object.freeze({
  background: '#0b0d10', // outside the map
  route: '#22c55e',
  obstacle: '#fb923c',
  scan: '#ef4444',
  robotFill: 'rgba(59, 130, 246, 0.55)',
  robotEdge: '#60a5fa',
  robotStale: 'rgba(141, 151, 165, 0.55)',
  heading: '#ffffff',
  ring: '#e100ff', // robot_radius + z_safe: the clearance the controller keeps
  goal: '#06b6d4',
  waypoint: '#facc15',
  waypointDone: '#a3a3a3',
  preview: '#f0abfc',
  covariance: '#a3e635', // the localization's 2-sigma position ellipse at the robot
  teleopLimit: '#fde047', // the obstacle that limited the last teleop command
});
