// Parameter form generated from the server's schema (hello.params_schema): per parameter a slider
// and a number field with unit, range and doc tooltip. Values shown are the server's; an edit is
// sent as set_params and shown pending until the server confirms (ack, then the params
// broadcast); a refusal shows the server's message beside the field and reverts it.

const SLIDER_STEPS = 400; // slider resolution across [min, max]
const SLIDER_SETTLE_MS = 400; // keyboard steps on a slider are sent once they pause this long

/** The group a parameter is shown in (issue 19: controller, planner, route, safety). */
export function paramGroup(name) {
  if (/^(z_safe|robot_radius|safety_margin|point_radius|cbf_|max_)/.test(name)) return 'safety';
  if (/^(waypoint_|stuck_|recovery_|route_)/.test(name)) return 'route';
  if (/^(k\d|clf_|alpha|control_period|goal_|slowdown_|align_|avoid_|scan_|track_)/.test(name)) return 'controller';
  return 'planner';
}
export const GROUPS = ['safety', 'controller', 'route', 'planner'];

/**
 * Built-in presets: values from the schema (defaults, or scaled within each range). A preset is
 * sent as one set_params with every value it names; the server checks them together.
 */
export const PRESETS = {
  defaults: { doc: 'every parameter back to its default', values: (schema) => Object.fromEntries(schema.map((p) => [p.name, p.default])) },
  cautious: {
    doc: 'slower (max_speed ×0.5, avoid_speed ×0.5) with a wider safety distance (z_safe ×1.5)',
    values: (schema) => scaled(schema, { max_speed: 0.5, avoid_speed: 0.5, z_safe: 1.5 }),
  },
  brisk: {
    doc: 'faster in open space (max_speed ×1.25) with the default safety distance',
    values: (schema) => ({ ...scaled(schema, { max_speed: 1.25 }), ...pick(schema, ['z_safe']) }),
  },
};
const pick = (schema, names) => Object.fromEntries(schema.filter((p) => names.includes(p.name)).map((p) => [p.name, p.default]));
function scaled(schema, factors) {
  const out = {};
  for (const p of schema) {
    if (!(p.name in factors)) continue;
    const v = Math.min(p.max, Math.max(p.min, p.default * factors[p.name]));
    out[p.name] = p.integer ? Math.round(v) : Number(v.toPrecision(6));
  }
  return out;
}
const PRESET_STORE = 'safenav.param-presets';

function fmt(value) {
  if (!Number.isFinite(value)) return '';
  return String(Number(value.toPrecision(6)));
}

class ParamRow {
  constructor(spec, onCommit) {
    this.spec = spec;
    this.confirmed = spec.value ?? spec.default;
    this.pending = null; // value sent, not yet confirmed
    const id = `param-${spec.name}`;
    this.label = document.createElement('label');
    this.label.className = 'param-label';
    this.label.htmlFor = id;
    this.label.textContent = spec.name;
    const unit = document.createElement('span');
    unit.className = 'unit';
    unit.textContent = spec.unit ? `[${spec.unit}]` : '';
    this.label.append(unit);
    this.label.title = `${spec.doc ?? ''}\nrange ${spec.min} … ${spec.max}${spec.unit ? ' ' + spec.unit : ''}, default ${spec.default}`.trim();

    this.slider = document.createElement('input');
    this.slider.type = 'range';
    this.slider.min = String(spec.min);
    this.slider.max = String(spec.max);
    // Whole-number parameters (schema "integer": true, e.g. a milestone count) step by integers.
    const span = spec.max - spec.min;
    this.slider.step = String(spec.integer ? Math.max(1, Math.round(span / SLIDER_STEPS)) : span / SLIDER_STEPS);
    this.slider.name = spec.name;
    this.slider.setAttribute('aria-label', `${spec.name} slider`);
    this.slider.title = this.label.title;

    this.number = document.createElement('input');
    this.number.type = 'number';
    this.number.id = id;
    this.number.name = spec.name;
    this.number.step = spec.integer ? '1' : 'any';
    this.number.title = this.label.title;

    this.reset = document.createElement('button');
    this.reset.type = 'button';
    this.reset.className = 'small';
    this.reset.textContent = '↺';
    this.reset.title = `reset ${spec.name} to its default (${spec.default})`;

    this.msg = document.createElement('div');
    this.msg.className = 'param-row-msg';
    this.msg.dataset.param = spec.name;

    // Sent once per release: a drag sends on pointer-up ("change"); keyboard steps each fire
    // "change", so they are sent once the keys pause (SLIDER_SETTLE_MS), not once per step.
    let settle = 0;
    let pointer = false;
    const send = () => {
      clearTimeout(settle);
      settle = 0;
      if (Number(this.slider.value) !== this.confirmed || this.pending !== null) onCommit(this, Number(this.slider.value));
    };
    this.slider.addEventListener('input', () => { this.number.value = fmt(Number(this.slider.value)); });
    this.slider.addEventListener('pointerdown', () => { pointer = true; });
    this.slider.addEventListener('change', () => {
      clearTimeout(settle);
      if (pointer) { pointer = false; send(); } else settle = setTimeout(send, SLIDER_SETTLE_MS);
    });
    this.slider.addEventListener('blur', () => { if (settle) send(); });
    this.number.addEventListener('change', () => onCommit(this, this.number.value.trim() === '' ? NaN : Number(this.number.value)));
    this.number.addEventListener('keydown', (e) => {
      if (e.key === 'Escape') this.show(this.confirmed, true);
    });
    this.reset.addEventListener('click', () => onCommit(this, spec.default));
    this.show(this.confirmed);
  }

  elements() {
    return [this.label, this.slider, this.number, this.reset, this.msg];
  }

  /** Shown for a search: the name or the description contains every word. */
  matches(words) {
    const hay = `${this.spec.name} ${this.spec.doc ?? ''} ${paramGroup(this.spec.name)}`.toLowerCase();
    return words.every((w) => hay.includes(w));
  }

  setHidden(hidden) {
    for (const el of this.elements()) el.hidden = hidden;
  }

  /** Shows value; a broadcast does not overwrite what the user is typing, a revert does (force). */
  show(value, force = false) {
    this.slider.value = String(value);
    if (force || document.activeElement !== this.number) this.number.value = fmt(value);
  }

  setState(kind, text = '') {
    this.number.classList.toggle('pending', kind === 'pending');
    this.number.classList.toggle('refused', kind === 'error');
    this.msg.dataset.level = kind;
    this.msg.textContent = text;
  }
}

export class ParamsPanel {
  #form;
  #status;
  #conn;
  #log;
  #rows = new Map(); // name -> ParamRow
  #enabled = false; // connected
  #locked = ''; // why this page may not change parameters now ('' = it may)
  #schema = [];
  #groups = new Map(); // group -> <details>
  #search;
  #presetSelect;
  #presetApply;
  #presetSave;

  /** log(level, message) reports to the event log; tools: {search, preset, apply, save} (optional). */
  constructor(form, status, connection, log, tools = {}) {
    this.#form = form;
    this.#status = status;
    this.#conn = connection;
    this.#log = log;
    this.#search = tools.search;
    this.#presetSelect = tools.preset;
    this.#presetApply = tools.apply;
    this.#presetSave = tools.save;
    this.#search?.addEventListener('input', () => this.filter(this.#search.value));
    this.#presetApply?.addEventListener('click', () => this.applyPreset(this.#presetSelect.value));
    this.#presetSave?.addEventListener('click', () => this.savePreset());
  }

  /** Shows only parameters matching the words of `text` (name, description, group). */
  filter(text) {
    const words = String(text).toLowerCase().split(/\s+/).filter(Boolean);
    const shown = new Map();
    for (const row of this.#rows.values()) {
      const ok = row.matches(words);
      row.setHidden(!ok);
      const g = paramGroup(row.spec.name);
      shown.set(g, (shown.get(g) ?? 0) + (ok ? 1 : 0));
    }
    for (const [g, box] of this.#groups) {
      box.hidden = !shown.get(g);
      if (words.length && shown.get(g)) box.open = true;
    }
  }

  #stored() {
    try { return JSON.parse(localStorage.getItem(PRESET_STORE) ?? '{}') ?? {}; } catch { return {}; }
  }

  #renderPresets() {
    const sel = this.#presetSelect;
    if (!sel) return;
    const keep = sel.value;
    const option = (value, text, title) => {
      const o = document.createElement('option');
      o.value = value;
      o.textContent = text;
      o.title = title;
      return o;
    };
    sel.replaceChildren(...Object.entries(PRESETS).map(([k, p]) => option(k, k, p.doc)),
      ...Object.keys(this.#stored()).map((k) => option(`saved:${k}`, `${k} (saved)`, 'saved in this browser')));
    if ([...sel.options].some((o) => o.value === keep)) sel.value = keep;
  }

  /** The values a preset would send (only parameters this server has, within their ranges). */
  presetValues(key) {
    const known = new Map(this.#schema.map((p) => [p.name, p]));
    const raw = key.startsWith('saved:') ? this.#stored()[key.slice(6)] ?? {} : PRESETS[key]?.values(this.#schema) ?? {};
    return Object.fromEntries(Object.entries(raw).filter(([n, v]) => known.has(n) && Number.isFinite(v)
      && v >= known.get(n).min && v <= known.get(n).max));
  }

  async applyPreset(key) {
    const values = this.presetValues(key);
    const names = Object.keys(values);
    if (!names.length) return;
    try {
      await this.#conn.request('set_params', { values });
      this.setValues(values);
      this.#status.textContent = `preset ${key.replace(/^saved:/, '')}: ${names.length} parameters set`;
      this.#log('info', `preset ${key.replace(/^saved:/, '')} applied (${names.map((n) => `${n} = ${fmt(values[n])}`).join(', ')})`);
    } catch (e) {
      this.#status.textContent = `preset refused: ${e.message}`;
      this.#log('error', `preset ${key} refused: ${e.message}`);
    }
  }

  /** Saves the current values (those differing from the defaults) as a named preset in this browser. */
  savePreset(name = prompt('name of the preset (saved in this browser)')) {
    if (!name) return;
    const values = {};
    for (const row of this.#rows.values()) if (row.confirmed !== row.spec.default) values[row.spec.name] = row.confirmed;
    const all = this.#stored();
    all[name] = values;
    localStorage.setItem(PRESET_STORE, JSON.stringify(all));
    this.#renderPresets();
    this.#presetSelect.value = `saved:${name}`;
  }

  /** (Re)builds the form from hello.params_schema. */
  setSchema(schema) {
    this.#form.replaceChildren();
    this.#rows.clear();
    this.#groups.clear();
    const usable = (Array.isArray(schema) ? schema : []).filter(
      (p) => p && typeof p.name === 'string' && Number.isFinite(p.min) && Number.isFinite(p.max) && p.max > p.min);
    this.#schema = usable;
    for (const g of GROUPS) {
      const specs = usable.filter((p) => paramGroup(p.name) === g);
      if (!specs.length) continue;
      const box = document.createElement('details');
      box.className = 'param-group';
      box.dataset.group = g;
      box.open = g === 'safety';
      const summary = document.createElement('summary');
      summary.textContent = `${g} (${specs.length})`;
      const grid = document.createElement('div');
      grid.className = 'param-grid';
      box.append(summary, grid);
      this.#form.append(box);
      this.#groups.set(g, box);
      for (const spec of specs) {
        const row = new ParamRow(spec, (r, v) => this.#commit(r, v));
        this.#rows.set(spec.name, row);
        grid.append(...row.elements());
      }
    }
    this.#renderPresets();
    if (this.#search?.value) this.filter(this.#search.value);
    this.#status.textContent = usable.length ? '' : 'the server offers no tunable parameters';
    this.setEnabled(this.#enabled);
  }

  /** Server's values (params broadcast or GET): they are the truth; pending rows matching them are confirmed. */
  setValues(values) {
    if (!values || typeof values !== 'object') return;
    for (const [name, value] of Object.entries(values)) {
      const row = this.#rows.get(name);
      if (!row || !Number.isFinite(value)) continue;
      row.confirmed = value;
      if (row.pending !== null && Math.abs(row.pending - value) <= 1e-9 * Math.max(1, Math.abs(value))) {
        row.pending = null;
        row.setState('');
      }
      if (row.pending === null) row.show(value);
    }
  }

  setEnabled(enabled) {
    this.#enabled = enabled;
    for (const row of this.#rows.values()) {
      for (const el of [row.slider, row.number, row.reset]) {
        el.disabled = !enabled || this.#locked !== '';
        // Each control keeps its own tooltip (the reset button says what it resets to).
        el.dataset.baseTitle ??= el.title;
        el.title = this.#locked ? `${el.dataset.baseTitle}\n\nread-only: ${this.#locked}` : el.dataset.baseTitle;
      }
    }
    for (const el of [this.#presetApply, this.#presetSelect]) if (el) el.disabled = !enabled || this.#locked !== '';
    if (!enabled && this.#rows.size) this.#status.textContent = 'not connected: values may be out of date';
    else if (this.#rows.size) this.#status.textContent = this.#locked ? `read-only: ${this.#locked}` : '';
  }

  /** Why parameters cannot be changed now (role, lease); '' allows it. The values stay visible. */
  setLocked(why) {
    if (why === this.#locked) return;
    this.#locked = why;
    this.setEnabled(this.#enabled);
  }

  async #commit(row, value) {
    const { name, unit } = row.spec;
    if (!Number.isFinite(value)) {
      row.setState('error', `${name}: not a number`);
      row.show(row.confirmed, true);
      return;
    }
    row.pending = value;
    row.setState('pending', `sending ${name} = ${fmt(value)}${unit ? ' ' + unit : ''}…`);
    try {
      await this.#conn.request('set_params', { values: { [name]: value } });
      if (row.pending === value) {
        // Accepted: the params broadcast normally follows; until then the accepted value stands.
        row.confirmed = value;
        row.pending = null;
        row.setState('');
        row.show(value, true);
      }
      this.#log('info', `${name} set to ${fmt(value)}${unit ? ' ' + unit : ''}`);
    } catch (e) {
      if (row.pending !== value) return;
      row.pending = null;
      row.setState('error', e.message);
      row.show(row.confirmed, true);
      this.#log('error', `${name} refused: ${e.message}`);
    }
  }
}
