// Mission builder: shift-click adds waypoints to a draft (model.mission.draft); Send turns the draft
// into the server's mission (model.mission.active once acknowledged); Clear empties the draft.

const deg = (rad) => `${((rad * 180) / Math.PI).toFixed(0)}°`;

export class MissionPanel {
  #list;
  #send;
  #clear;
  #model;
  #changed;
  #locked = ''; // why a mission cannot be sent now ('' = it can)

  /** sendMission(goals) returns a promise; changed() redraws the map layer. */
  constructor({ list, send, clear }, model, sendMission, changed) {
    this.#list = list;
    this.#send = send;
    this.#clear = clear;
    this.#model = model;
    this.#changed = changed;
    send.addEventListener('click', async () => {
      const goals = model.mission.draft.map(({ x, y, yaw }) => ({ x, y, yaw }));
      if (!goals.length) return;
      send.disabled = true;
      try {
        await sendMission(goals);
        model.mission.active = goals;
        model.mission.draft = [];
      } catch {
        // sendMission reported the refusal; the draft stays for another try.
      }
      this.render();
    });
    clear.addEventListener('click', () => {
      model.mission.draft = [];
      this.render();
    });
    this.render();
  }

  /** The mission the server runs, from state.mission and state.nav. */
  showProgress(el, state) {
    const m = state.mission;
    const running = m && m.count > 1 && ['planning', 'driving', 'paused'].includes(state.nav);
    const text = running ? `server mission: waypoint ${Math.min(m.index + 1, m.count)} of ${m.count} (${state.nav})` : '';
    if (el.textContent !== text) el.textContent = text;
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

  render() {
    const draft = this.#model.mission.draft;
    this.#list.replaceChildren(...draft.map((p, i) => {
      const li = document.createElement('li');
      const text = document.createElement('span');
      text.textContent = `(${p.x.toFixed(2)}, ${p.y.toFixed(2)}) ${deg(p.yaw)}`;
      const remove = document.createElement('button');
      remove.type = 'button';
      remove.className = 'small';
      remove.textContent = '✕';
      remove.title = `remove waypoint ${i + 1}`;
      remove.addEventListener('click', () => {
        draft.splice(i, 1);
        this.render();
      });
      li.append(text, remove);
      return li;
    }));
    this.#send.disabled = draft.length === 0 || this.#locked !== '';
    this.#send.title = this.#locked ? `Send the mission: ${this.#locked}` : 'Send the waypoints to the server as one mission';
    this.#clear.disabled = draft.length === 0;
    this.#send.textContent = draft.length ? `Send mission (${draft.length})` : 'Send mission';
    this.#changed();
  }
}
