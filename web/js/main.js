// Wiring only: builds the view, the layer stack, the panels and the connection, and routes
// server messages to them. Each piece's behaviour lives in its own module.
import { View } from './view.js';
import { Connection, Status } from './connection.js';
import { Scene } from './scene.js';
import { colors } from './colors.js';
import { MapLayer } from './layers/map_layer.js';
import { routeLayer } from './layers/route_layer.js';
import { obstaclesLayer } from './layers/obstacles_layer.js';
import { scanLayer } from './layers/scan_layer.js';
import { missionLayer } from './layers/mission_layer.js';
import { goalLayer } from './layers/goal_layer.js';
import { robotLayer } from './layers/robot_layer.js';
import { previewLayer } from './layers/preview_layer.js';
import { scaleLayer } from './layers/scale_layer.js';
import { localizationLayer } from './layers/localization_layer.js';
import { MapInput } from './map_input.js';
import { ParamsPanel } from './params.js';
import { StatusPanel } from './status_panel.js';
import { EventLog } from './event_log.js';
import { MissionPanel } from './mission_panel.js';
import { ZonesPanel } from './zones_panel.js';
import { NavPanel } from './nav_panel.js';
import { EstopControl } from './estop.js';
import { AccessState } from './access.js';
import { ControlPanel } from './control_panel.js';
import { SignIn, tokenStore } from './sign_in.js';
import { applyGates } from './gates.js';
import { RecordingPanel } from './recording_panel.js';
import { ReplayConnection } from './replay/replay_connection.js';
import { Timeline } from './replay/timeline.js';
import { Teleop, teleopLayer } from './teleop.js';
import { ClearanceOverlay } from './clearance_overlay.js';
import { fetchPlotHistory } from './plot_history.js';

const STALE_AFTER_S = 1.0; // [s] no state frame for this long: robot greyed, status says stale
const NOTICE_MS = 6000; // how long a refusal stays over the map
const HEARTBEAT_MS = 1000; // while in control: "still here" (docs/security.md asks for >= 1 Hz)
const $ = (id) => document.getElementById(id);

/** Everything the layers draw from. */
const model = {
  state: null, // newest state message
  scan: null, // newest scan (may arrive less often than state)
  stateAt: 0, // performance.now() of the newest state [ms]
  stale: true,
  mission: { draft: [], active: [] },
  preview: null, // pose under construction by the pointer
};

const view = new View();
const stack = $('map-stack');
const scene = new Scene(stack, view, model);
const log = new EventLog($('log'), $('log-clear'), { level: $('log-level'), filter: $('log-filter'), download: $('log-download') });
const navPanel = new NavPanel($('nav-feedback'));
// `safenav --replay FILE` prints the UI's address with ?replay: the recording, with a timeline.
const replayMode = new URLSearchParams(location.search).has('replay');
const wsBase = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}`;
const conn = replayMode ? new ReplayConnection(`${wsBase}/`) : new Connection(`${wsBase}/ws`);
document.body.classList.toggle('replay', replayMode);
const timeline = replayMode
  ? new Timeline(conn, { bar: $('replay-bar'), play: $('replay-play'), scrub: $('replay-scrub'), time: $('replay-time'), speed: $('replay-speed') })
  : null;
const status = new StatusPanel($('status'));
const params = new ParamsPanel($('params'), $('params-status'), conn, (level, text) => log.add(level, text),
  { search: $('params-search'), preset: $('params-preset'), apply: $('params-preset-apply'), save: $('params-preset-save') });
const access = new AccessState();
const estop = new EstopControl($('estop-btn'), $('release-btn'), conn, (level, text) => log.add(level, text), { headers: tokenStore.headers });

let fitPending = true; // fit the view once the first map (or a changed map) is drawn
const mapLayer = new MapLayer((message) => {
  $('map-status').textContent = message;
  if (message) return;
  if (fitPending) fitToMap();
  fitPending = false;
  scene.invalidate('map');
});
mapLayer.requestHeaders = tokenStore.headers;
// Zones: drawn above the map, below everything the robot does (zones_panel.js). Its layer is
// added first and its input attached once the input canvas exists.
const zoneLayerRef = { name: 'zones', draw: (...a) => zones?.layer().draw(...a) };
const clearanceLayer = new ClearanceOverlay((meta) => {
  const b = meta.bands;
  $('clearance-legend').textContent = `clearance for robot_radius ${b.robot_radius.toFixed(2)} + z_safe ${b.z_safe.toFixed(2)} + margin ${b.margin.toFixed(2)} m:`
    + ' red = kept out by the barriers, amber = no goal or route, green = goals and routes fit';
  scene.invalidate('clearance');
}, (text) => { $('clearance-legend').textContent = text; });
clearanceLayer.requestHeaders = tokenStore.headers;
for (const layer of [mapLayer, clearanceLayer, zoneLayerRef, routeLayer, obstaclesLayer, scanLayer, missionLayer, goalLayer, localizationLayer, robotLayer, teleopLayer, scaleLayer]) scene.addLayer(layer);
scene.setVisible('clearance', false);
const inputCanvas = scene.addLayer(previewLayer, { className: 'input' });
const zones = new ZonesPanel({
  shape: $('zone-shape'), kind: $('zone-kind'), value: $('zone-value'), list: $('zone-list'),
  send: $('zone-send'), download: $('zone-download'), clear: $('zone-clear'), status: $('zone-status'),
}, {
  canvas: inputCanvas, view, map: () => mapLayer.meta, headers: tokenStore.headers,
  request: (op, fields) => command(op, fields, null), log: (level, text) => log.add(level, text),
  invalidate: () => scene.invalidate('zones'), active: () => input.tool === 'zone',
});

function fitToMap() {
  const b = mapLayer.bounds();
  if (b) view.fit(b.minX, b.minY, b.maxX, b.maxY);
}

let noticeTimer = 0;
/** Shows text over the map for NOTICE_MS; `kind` names it for clearNotice. */
function notice(level, text, kind = '') {
  const el = $('map-notice');
  el.dataset.level = level;
  el.dataset.kind = kind;
  el.textContent = text;
  el.hidden = false;
  clearTimeout(noticeTimer);
  noticeTimer = setTimeout(() => { el.hidden = true; }, NOTICE_MS);
}

/** Hides the notice over the map if it is of this kind (its cause has gone). */
function clearNotice(kind) {
  const el = $('map-notice');
  if (!el.hidden && el.dataset.kind === kind) el.hidden = true;
}

/** Sends a command; logs success, shows a refusal over the map and in the log. Returns the promise. */
function command(op, fields, describe) {
  const p = conn.request(op, fields);
  p.then(() => describe && log.add('info', describe), (e) => {
    const text = `${op} refused: ${e.message}`;
    // A refusal because of the emergency stop goes away with the stop (clearNotice below).
    notice('error', text, /emergency stop/i.test(e.message) ? 'estop' : '');
    log.add('error', text);
  });
  return p;
}

const fmtPose = (p) => `(${p.x.toFixed(2)}, ${p.y.toFixed(2)}, ${((p.yaw * 180) / Math.PI).toFixed(0)}°)`;
const missionPanel = new MissionPanel({
  list: $('mission-list'), send: $('mission-send'), clear: $('mission-clear'), save: $('mission-save'), load: $('mission-load'),
  file: $('mission-file'), loop: $('mission-loop'), goalForm: $('goal-form'), gx: $('goal-x'), gy: $('goal-y'), gyaw: $('goal-yaw'),
  goalAdd: $('goal-add'), goalSend: $('goal-send'), status: $('mission-status'),
}, model, (goals) => command('mission', { goals }, `mission of ${goals.length} waypoints sent`), () => scene.invalidate('mission'), {
  // A typed goal goes the same way as a clicked one (refused here with the reason if not allowed).
  sendGoal: (p) => sendPose('goal', p),
  log: (level, text) => log.add(level, text),
});

const POSE_OP = { goal: 'goal', waypoint: 'mission', pose: 'set_initial_pose', estimate: 'set_pose_estimate' };
/** A pose from the map (click, drag) or the typed-goal form: goal, mission waypoint or initial pose. */
function sendPose(kind, pose) {
  const p = { x: pose.x, y: pose.y, yaw: pose.yaw };
  // Refused here with the reason (nothing sent) rather than by a round trip to the server.
  const why = access.why(POSE_OP[kind]);
  if (why) {
    notice('warn', `${kind === 'waypoint' ? 'mission waypoint' : kind} not set: ${why}`);
    log.add('warn', `${kind} not sent: ${why}`);
    return;
  }
  if (kind === 'waypoint') missionPanel.add(p);
  else if (kind === 'pose') command('set_initial_pose', { pose: p }, `initial pose set to ${fmtPose(p)}`);
  else if (kind === 'estimate') command('set_pose_estimate', { pose: p }, `pose estimate set to ${fmtPose(p)}`);
  else command('goal', { pose: p }, `goal sent ${fmtPose(p)}`);
}

const input = new MapInput(inputCanvas, view, {
  onPose: sendPose,
  onPreview: (pose) => {
    model.preview = pose;
    scene.invalidate('preview');
  },
  onCursor: (w) => { $('map-cursor').textContent = w ? `x ${w.x.toFixed(2)}  y ${w.y.toFixed(2)} m` : ''; },
  getReferencePose: (kind) => {
    const draft = model.mission.draft;
    if (kind === 'waypoint' && draft.length) return draft[draft.length - 1];
    return model.state?.pose ?? null;
  },
});

// ---- toolbar and keys -------------------------------------------------------------------
function setTool(tool) {
  input.tool = tool;
  stack.dataset.tool = tool;
  for (const b of document.querySelectorAll('.tool')) b.setAttribute('aria-pressed', String(b.dataset.tool === tool));
}
for (const b of document.querySelectorAll('.tool')) b.addEventListener('click', () => setTool(b.dataset.tool));
$('fit-btn').addEventListener('click', fitToMap);
$('global-loc-btn').addEventListener('click', () => {
  const why = access.why('global_localization');
  if (why) {
    notice('warn', `global localization not started: ${why}`);
    return;
  }
  command('global_localization', {}, 'global localization started: particles spread over the whole map');
});
for (const box of document.querySelectorAll('.layer-toggle input')) {
  box.addEventListener('change', () => scene.setVisible(box.value, box.checked));
}
$('clearance-toggle').addEventListener('change', (e) => {
  clearanceLayer.setShown(e.target.checked);
  $('clearance-legend').hidden = !e.target.checked;
});
const followBtn = $('follow-btn');
followBtn.addEventListener('click', () => followBtn.setAttribute('aria-pressed', String(followBtn.getAttribute('aria-pressed') !== 'true')));
// No log line on the ack: the navigator's own event ("paused", "resumed") is the one entry.
$('pause-btn').addEventListener('click', () => command('pause', {}, null));
$('resume-btn').addEventListener('click', () => command('resume', {}, null));
$('cancel-btn').addEventListener('click', () => command('cancel', {}, 'goal cancelled'));
window.addEventListener('keydown', (e) => {
  if (e.target instanceof HTMLInputElement || e.ctrlKey || e.metaKey || e.altKey) return;
  const key = e.key.toLowerCase();
  if (key === 'escape') {
    input.cancel();
    zones.cancel();
  }
  else if (key === 'g') setTool('goal');
  else if (key === 'i') setTool('pose');
  else if (key === 'e') setTool('estimate');
  else if (key === 'h') setTool('pan');
  else if (key === 'z') setTool('zone');
  else if (key === 'f') fitToMap();
  else if (key === 't') teleop.setArmed(!teleop.armed);
});

// ---- server messages --------------------------------------------------------------------
function chip(id, text, level) {
  const el = $(id);
  el.textContent = text;
  el.dataset.level = level;
}

// ---- access: who am I, who drives, which controls are open to this page ------------------
const signIn = new SignIn(conn, access, (level, text) => log.add(level, text), (ack) => {
  clearNotice('sign-in');
  status.setConnection(Status.CONNECTED, { ...conn.hello, role: ack.roles });
  if (ack.params_schema) params.setSchema(ack.params_schema);
  params.setEnabled(true);
  loadPlotHistory();
  if (ack.map) {
    fitPending ||= mapLayer.meta?.image !== ack.map.image;
    mapLayer.setMap(ack.map);
  }
  if (ack.zones) zones.setServerZones(ack.zones);
});
const controlPanel = new ControlPanel(access, {
  act: (op, fields, describe) => command(op, fields, describe).catch(() => {}),
  signIn: async (token) => {
    const refusal = await signIn.signIn(token);
    applyAccess();
    return refusal;
  },
  signOut: () => signIn.signOut(),
});

const recordingPanel = new RecordingPanel({ button: $('record-btn'), status: $('record-status') },
  (op) => conn.request(op), (level, text) => log.add(level, text));

function applyAccess() {
  controlPanel.render();
  applyGates(access, { params, missionPanel, estop, stack });
  recordingPanel.setLocked(replayMode ? 'this is a recording' : access.why('record_start'));
}

setInterval(() => {
  if (access.inControl && conn.isOpen) conn.request('heartbeat').catch(() => {});
}, HEARTBEAT_MS);

const teleop = new Teleop({ button: $('teleop-btn'), speed: $('teleop-speed'), pad: $('teleop-pad'), knob: $('teleop-knob'), status: $('teleop-status') },
  conn, access, (level, text) => log.add(level, text));

// Gaining or losing control is said where the operator looks, not only in the log.
let wasInControl = false;
function controlChanged() {
  wasInControl = access.inControl;
  if (access.inControl) {
    log.add('info', 'you are in control of the robot');
    return;
  }
  const now = access.holder === null ? 'nobody is in control: the robot is paused' : `${access.holderText()} is in control now`;
  notice('warn', `you are no longer in control: ${now}`);
  log.add('warn', `you are no longer in control: ${now}`);
}

let wasConnected = false;
conn.addEventListener('status', (e) => {
  const { status: s, retryInMs } = e.detail;
  const connected = s === Status.CONNECTED;
  if (!connected) access.onDisconnect();
  chip('conn-status', connected ? 'connected' : s === Status.RECONNECTING ? `reconnecting in ${(retryInMs / 1000).toFixed(1)} s` : s,
    connected ? 'ok' : 'error');
  status.setConnection(s, conn.hello);
  params.setEnabled(connected);
  stack.classList.toggle('offline', !connected && model.state !== null);
  $('map-offline').hidden = connected || model.state === null;
  estop.show(estop.engaged, model.state?.estop?.reason ?? '', connected);
  if (wasConnected && !connected) log.add('error', 'connection to the server lost: reconnecting');
  wasConnected = connected;
  applyAccess();
});

conn.addEventListener('hello', (e) => {
  const h = e.detail;
  log.add('info', `connected to ${h.server ?? 'server'} (protocol ${h.protocol}, session ${h.session ?? '?'}, role ${h.role ?? '?'})`);
  if (h.protocol !== 1) log.add('warn', `server speaks protocol ${h.protocol}; this UI was written for protocol 1`);
  access.onHello(h);
  status.setConnection(Status.CONNECTED, h);
  applyAccess();
  if (h.auth_required) {
    // No map, parameters or state for a stranger: sign in with the tab's token, or ask for one.
    signIn.resume().then((refusal) => {
      applyAccess();
      if (refusal === null) notice('warn', 'this server requires a token: sign in (Access panel) to watch and drive; STOP works without one', 'sign-in');
      else if (refusal) controlPanel.showSignInError(`stored token refused: ${refusal}`);
    });
    return;
  }
  params.setSchema(h.params_schema);
  params.setEnabled(true);
  loadPlotHistory();
  // A reconnect may be to a restarted server with another map: always reload it.
  fitPending ||= mapLayer.meta?.image !== h.map?.image;
  mapLayer.setMap(h.map);
  zones.setServerZones(h.zones);
});
conn.addEventListener('zones', (e) => {
  const n = e.detail.filters?.length ?? 0;
  log.add('info', n ? `zones: ${n} mask(s) from ${e.detail.source}` : 'zones: none');
  zones.setServerZones(e.detail);
});

conn.addEventListener('map', (e) => {
  fitPending = true;
  log.add('info', `map version ${e.detail.version} (${e.detail.width}×${e.detail.height} cells)`);
  mapLayer.setMap(e.detail);
});

conn.addEventListener('params', (e) => params.setValues(e.detail.values));
conn.addEventListener('event', (e) => {
  log.add(e.detail.level, e.detail.message, { t: e.detail.t, source: 'server' });
  navPanel.onEvent(e.detail.message, e.detail.t);
  // Errors (a plan that failed, a device fault) also go where the operator is looking.
  if (e.detail.level === 'error') notice('error', String(e.detail.message));
});
// The server's kept events, sent on connect: what happened before this page (re)loaded.
conn.addEventListener('events', (e) => {
  const events = Array.isArray(e.detail.events) ? e.detail.events : [];
  log.setHistory(events);
  navPanel.pauseReason = '';
  for (const ev of events) navPanel.onEvent(ev.message, ev.t);
  if (model.state) navPanel.update(model.state);
});
conn.addEventListener('error', (e) => {
  if (e.detail.id == null) log.add('error', `server: ${e.detail.code}: ${e.detail.message}`);
});

let lastNav = null;
let centeredOnRobot = false;
let plots = null;
conn.addEventListener('state', (e) => {
  const s = e.detail;
  model.state = s;
  model.stateAt = performance.now();
  model.stale = false;
  const layers = ['route', 'obstacles', 'goal', 'robot', 'mission', 'localization', 'teleop'];
  if (s.scan) {
    model.scan = s.scan;
    layers.push('scan');
  }
  scene.invalidate(...layers);
  access.onControl(s.control);
  if (access.inControl !== wasInControl) controlChanged();
  applyAccess();
  status.setState(s);
  recordingPanel.update(s.recording);
  missionPanel.showProgress($('mission-progress'), s);
  plots?.push(s);
  teleop.show(s);
  log.setClock(s.t);
  navPanel.update(s);
  estop.show(Boolean(s.estop?.engaged), s.estop?.reason ?? '', conn.isOpen);
  if (!s.estop?.engaged) clearNotice('estop');
  if (s.fault) chip('nav-chip', `nav: ${s.nav ?? '?'} (${s.fault}: press resume)`, 'error');
  else chip('nav-chip', `nav: ${s.nav ?? '?'}`, s.nav === 'estop' || s.nav === 'failed' ? 'error' : s.nav === 'driving' || s.nav === 'planning' || s.nav === 'teleop' ? 'active' : s.nav === 'reached' ? 'ok' : 'idle');
  chip('mode-chip', `mode: ${s.mode ?? '?'}`, s.mode === 'z2' ? 'warn' : 'ok');
  if (s.nav !== lastNav && lastNav !== null) log.add(s.nav === 'failed' ? 'error' : 'info', `navigation: ${lastNav} → ${s.nav}`);
  lastNav = s.nav;
  const follow = followBtn.getAttribute('aria-pressed') === 'true';
  // Without a map to fit (yet), at least keep the robot in view.
  if (s.pose && (follow || (!mapLayer.meta && !centeredOnRobot))) {
    view.centerOn(s.pose.x, s.pose.y);
    centeredOnRobot = true;
  }
});

setInterval(() => {
  const ageS = (performance.now() - model.stateAt) / 1000;
  const stale = model.state !== null && ageS > STALE_AFTER_S;
  if (stale !== model.stale) {
    model.stale = stale;
    scene.invalidate('robot');
  }
  status.setAge(model.state?.seq ?? null, ageS, stale);
}, 250);

// The server's kept plot history, once per connection (and after signing in): a reload keeps it.
let plotHistory = null; // the newest fetch (the plots may load after it)
let plotHistoryLoads = 0; // histories put into the plots (tests)
function loadPlotHistory() {
  if (replayMode) return; // a recording has its own timeline; the replay server keeps no history
  plotHistory = fetchPlotHistory(tokenStore.headers()).catch((e) => {
    log.add('warn', `plot history unavailable: ${e.message}`);
    return [];
  });
  plotHistory.then((states) => {
    if (!plots) return;
    plots.loadHistory(states);
    plotHistoryLoads++;
  });
}

// Plots load separately so a missing uPlot costs the plots, not the map and the stop button.
import('./plots.js').then(({ Plots }) => {
  plots = new Plots($('plots'), { pause: $('plots-pause'), window: $('plots-window'), signals: $('plots-signals') });
  plotHistory?.then((states) => {
    plots.loadHistory(states);
    plotHistoryLoads++;
  });
}, (e) => {
  $('plots-status').dataset.level = 'error';
  $('plots-status').textContent = `plots unavailable: could not load uPlot (${e.message})`;
});

// Handle for tests and the browser console (read-only use).
window.safenav = {
  view, model, scene, mapLayer, zones, clearanceLayer, teleop, conn, colors, access, log, timeline,
  get plots() { return plots; },
  get plotHistoryLoads() { return plotHistoryLoads; },
};
conn.start();
