// Every control outside the access panel that needs a role or the control lease: disabled (never
// hidden) with the reason in its tooltip, from AccessState.why(op). The Release button's own text
// says who may release the emergency stop.
import { gate } from './control_panel.js';

const TITLES = {
  goal: 'Goal tool (G): click sets a goal, click-and-drag sets its heading, shift-click adds a mission waypoint',
  pose: 'Initial pose tool (I): click-and-drag tells the robot where it is',
  pause: 'Pause the current goal or mission',
  resume: 'Resume a paused goal or mission',
  cancel: 'Cancel the current goal or mission',
};

/** Label of the Release button: who may release the stop, on the button itself. */
export function releaseLabel(access) {
  if (access.why('release') === '') return access.inControl ? 'Release' : 'Release (takes control)';
  return access.otherInControl ? `Release: ${access.holder} only` : 'Release: operator in control only';
}

/** parts: {params, missionPanel, estop, stack} */
export function applyGates(access, { params, missionPanel, estop, stack }) {
  const $ = (id) => document.getElementById(id);
  gate(document.querySelector('.tool[data-tool="goal"]'), access.why('goal'), TITLES.goal);
  gate(document.querySelector('.tool[data-tool="pose"]'), access.why('set_initial_pose'), TITLES.pose);
  gate($('pause-btn'), access.why('pause'), TITLES.pause);
  gate($('resume-btn'), access.why('resume'), TITLES.resume);
  gate($('cancel-btn'), access.why('cancel'), TITLES.cancel);
  missionPanel.setLocked(access.why('mission'));
  params.setLocked(access.connected ? access.why('set_params') : '');
  stack.classList.toggle('view-only', access.connected && access.why('goal') !== '');
  estop.setReleaseRule(access.why('release'), releaseLabel(access));
}
