// Mission builder: shift-click adds waypoints to a draft (model.mission.draft); each row can be
// edited (x, y, yaw typed), moved (drag the row, or ↑/↓ for the keyboard) and removed. Send
// turns the draft into the server's mission (model.mission.active once acknowledged); Clear
// empties the draft. Save/Load use the YAML safenav-mission takes (mission_yaml.js); Loop sends
// the mission again each time it completes. The typed-goal form sends a goal (or adds a
// waypoint) without the pointer.

import { parseMission, missionYaml } from './mission_yaml.js';

const DEG = Math.PI / 180;
const fmt = (v, d) => String(Number(v.toFixed(d)));

function numberInput(value, label, step) {
  const el = document.createElement('input');
  el.type = 'number';
  el.step = step;
  el.value = value;
  el.className = 'wp-num';
  el.setAttribute('aria-label', label);
  el.title = label;
  return el;
}

export class MissionPanel {
  #el;
  #model;
  #changed;
  #sendMission;
  #sendGoal;
  #log;
  #locked = ''; // why a mission cannot be sent now ('' = it can)
  #dragFrom = -1;
  #loopedCount = 0; // completed loops of the active mission
  #lastNav = null;

  /**
   * el: {list, send, clear, save, load, file, loop, goalForm, gx, gy, gyaw, goalAdd, status};
   * sendMission(goals) and sendGoal(pose) return promises; changed() redraws the map layer;
   * log(level, text) reports.
   */
  constructor(el, model, sendMission, changed, { sendGoal = null, log = () => {} } = {}) {
    this.#el = el;
    this.#model = model;
    this.#changed = changed;
    this.#sendMission = sendMission;
    this.#sendGoal = sendGoal;
    this.#log = log;
    el.send.addEventListener('click', () => this.send());
    el.clear.addEventListener('click', () => {
      model.mission.draft = [];
      this.render();
    });
    el.save?.addEventListener('click', () => this.save());
    el.load?.addEventListener('click', () => el.file.click());
    el.file?.addEventListener('change', async () => {
      const f = el.file.files?.[0];
      if (f) this.loadText(await f.text(), f.name);
      el.file.value = '';
    });
    el.goalForm?.addEventListener('submit', (e) => {
      e.preventDefault();
      const p = this.#typedPose();
      if (p) this.#sendGoal?.(p);
    });
    el.goalAdd?.addEventListener('click', () => {
      const p = this.#typedPose();
      if (p) this.add(p);
    });
    this.render();
  }

  #typedPose() {
    const x = Number(this.#el.gx.value), y = Number(this.#el.gy.value);
    const yawDeg = this.#el.gyaw.value.trim() === '' ? 0 : Number(this.#el.gyaw.value);
    if (this.#el.gx.value.trim() === '' || this.#el.gy.value.trim() === '' || ![x, y, yawDeg].every(Number.isFinite)) {
      this.#status('error', 'type x and y in metres (yaw in degrees, optional)');
      return null;
    }
    this.#status('', '');
    return { x, y, yaw: Math.atan2(Math.sin(yawDeg * DEG), Math.cos(yawDeg * DEG)) };
  }

  #status(level, text) {
    if (!this.#el.status) return;
    this.#el.status.dataset.level = level;
    this.#el.status.textContent = text;
  }

  async send() {
    const goals = this.#model.mission.draft.map(({ x, y, yaw }) => ({ x, y, yaw }));
    if (!goals.length) return;
    this.#el.send.disabled = true;
    try {
      await this.#sendMission(goals);
      this.#model.mission.active = goals;
      this.#model.mission.draft = [];
      this.#loopedCount = 0;
    } catch {
      // sendMission reported the refusal; the draft stays for another try.
    }
    this.render();
  }

  /** The draft, else the mission sent last, as mission YAML (downloaded). */
  save() {
    const goals = this.#model.mission.draft.length ? this.#model.mission.draft : this.#model.mission.active;
    if (!goals.length) {
      this.#status('warn', 'nothing to save: add waypoints (shift-click) first');
      return '';
    }
    const text = missionYaml(goals, { comment: `${goals.length} goals, saved ${new Date().toISOString()}` });
    const a = document.createElement('a');
    a.href = URL.createObjectURL(new Blob([text], { type: 'application/yaml' }));
    a.download = 'mission.yaml';
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
    this.#status('', `saved ${goals.length} goals as mission.yaml`);
    return text;
  }

  /** A mission file's text becomes the draft; errors are shown, the draft is then kept. */
  loadText(text, name = 'mission') {
    try {
      const m = parseMission(text);
      this.#model.mission.draft = m.goals.map(({ x, y, yaw }) => ({ x, y, yaw }));
      const skipped = m.skipped ? ` (${m.skipped} wait/params steps skipped: the UI sends goals; safenav-mission runs them)` : '';
      this.#status(m.skipped ? 'warn' : '', `loaded ${m.goals.length} goals from ${name}${skipped}`);
      this.#log('info', `mission file ${name}: ${m.goals.length} goals loaded${skipped}`);
      this.render();
      return true;
    } catch (e) {
      this.#status('error', `${name}: ${e.message}`);
      this.#log('error', `mission file ${name} refused: ${e.message}`);
      return false;
    }
  }

  /** The mission the server runs, from state.mission and state.nav; Loop restarts it. */
  showProgress(el, state) {
    const m = state.mission;
    const running = m && m.count > 1 && ['planning', 'driving', 'paused'].includes(state.nav);
    const loops = this.#el.loop?.checked && this.#loopedCount ? ` · loop ${this.#loopedCount + 1}` : '';
    const text = running ? `server mission: waypoint ${Math.min(m.index + 1, m.count)} of ${m.count} (${state.nav})${loops}` : '';
    if (el.textContent !== text) el.textContent = text;
    const active = this.#model.mission.active;
    if (this.#el.loop?.checked && state.nav === 'reached' && this.#lastNav !== 'reached' && this.#lastNav !== null
      && active.length > 0 && m?.count === active.length && this.#locked === '') {
      this.#loopedCount++;
      this.#log('info', `mission complete: loop ${this.#loopedCount + 1} starts`);
      this.#sendMission(active).catch(() => { this.#el.loop.checked = false; });
    }
    this.#lastNav = state.nav;
  }

  /** Why sending is not possible now (role or control lease); '' enables it again. */
  setLocked(why) {
    if (why === this.#locked) return;
    this.#locked = why;
    this.render();
  }

  add(pose) {
    this.#model.mission.draft.push({ x: pose.x, y: pose.y, yaw: pose.yaw });
    this.render();
  }

  /** Moves waypoint i to position j (drag, or the ↑/↓ buttons). */
  move(i, j) {
    const d = this.#model.mission.draft;
    if (i < 0 || i >= d.length || j < 0 || j >= d.length || i === j) return;
    const [p] = d.splice(i, 1);
    d.splice(j, 0, p);
    this.render();
  }

  render() {
    const draft = this.#model.mission.draft;
    const focused = document.activeElement?.dataset?.wp; // keep focus across re-renders
    this.#el.list.replaceChildren(...draft.map((p, i) => {
      const li = document.createElement('li');
      li.draggable = true;
      li.dataset.index = String(i);
      li.title = 'drag to reorder';
      li.addEventListener('dragstart', (e) => {
        this.#dragFrom = i;
        e.dataTransfer.effectAllowed = 'move';
        e.dataTransfer.setData('text/plain', String(i));
      });
      li.addEventListener('dragover', (e) => { e.preventDefault(); li.classList.add('drop'); });
      li.addEventListener('dragleave', () => li.classList.remove('drop'));
      li.addEventListener('drop', (e) => {
        e.preventDefault();
        const from = this.#dragFrom >= 0 ? this.#dragFrom : Number(e.dataTransfer.getData('text/plain'));
        this.#dragFrom = -1;
        this.move(from, i);
      });
      const handle = document.createElement('span');
      handle.className = 'wp-handle';
      handle.textContent = `${i + 1}`;
      const fields = [['x', 'x [m]', fmt(p.x, 3), 'any'], ['y', 'y [m]', fmt(p.y, 3), 'any'], ['yaw', 'yaw [°]', fmt(p.yaw / DEG, 1), 'any']]
        .map(([key, label, value, step]) => {
          const input = numberInput(value, `waypoint ${i + 1} ${label}`, step);
          input.dataset.wp = `${i}:${key}`;
          input.addEventListener('change', () => {
            const v = Number(input.value);
            if (input.value.trim() === '' || !Number.isFinite(v)) {
              input.value = key === 'yaw' ? fmt(p.yaw / DEG, 1) : fmt(p[key], 3);
              return;
            }
            p[key] = key === 'yaw' ? Math.atan2(Math.sin(v * DEG), Math.cos(v * DEG)) : v;
            this.#changed();
          });
          return input;
        });
      const button = (text, title, fn, disabled = false) => {
        const b = document.createElement('button');
        b.type = 'button';
        b.className = 'small';
        b.textContent = text;
        b.title = title;
        b.disabled = disabled;
        b.addEventListener('click', fn);
        return b;
      };
      li.append(handle, ...fields,
        button('↑', `move waypoint ${i + 1} up`, () => this.move(i, i - 1), i === 0),
        button('↓', `move waypoint ${i + 1} down`, () => this.move(i, i + 1), i === draft.length - 1),
        button('✕', `remove waypoint ${i + 1}`, () => { draft.splice(i, 1); this.render(); }));
      return li;
    }));
    if (focused) this.#el.list.querySelector(`[data-wp="${focused}"]`)?.focus();
    const send = this.#el.send;
    send.disabled = draft.length === 0 || this.#locked !== '';
    send.title = this.#locked ? `Send the mission: ${this.#locked}` : 'Send the waypoints to the server as one mission';
    this.#el.clear.disabled = draft.length === 0;
    send.textContent = draft.length ? `Send mission (${draft.length})` : 'Send mission';
    if (this.#el.goalSend) {
      this.#el.goalSend.disabled = this.#locked !== '';
      this.#el.goalSend.title = this.#locked ? `Send this goal: ${this.#locked}` : 'Send this pose as the goal (Enter)';
    }
    this.#changed();
  }
}
