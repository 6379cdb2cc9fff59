// Parameter form generated from the server's schema (hello.params_schema): per parameter a slider
// and a number field with unit, range and doc tooltip. Values shown are the server's; an edit is
// sent as set_params and shown pending until the server confirms (ack, then the params
// broadcast); a refusal shows the server's message beside the field and reverts it.

const SLIDER_STEPS = 400; // slider resolution across [min, max]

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

    this.slider.addEventListener('input', () => { this.number.value = fmt(Number(this.slider.value)); });
    this.slider.addEventListener('change', () => onCommit(this, Number(this.slider.value)));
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

  /** log(level, message) reports to the event log. */
  constructor(form, status, connection, log) {
    this.#form = form;
    this.#status = status;
    this.#conn = connection;
    this.#log = log;
  }

  /** (Re)builds the form from hello.params_schema. */
  setSchema(schema) {
    this.#form.replaceChildren();
    this.#rows.clear();
    const usable = (Array.isArray(schema) ? schema : []).filter(
      (p) => p && typeof p.name === 'string' && Number.isFinite(p.min) && Number.isFinite(p.max) && p.max > p.min);
    for (const spec of usable) {
      const row = new ParamRow(spec, (r, v) => this.#commit(r, v));
      this.#rows.set(spec.name, row);
      this.#form.append(...row.elements());
    }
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
        el.title = this.#locked ? `${row.label.title}\n\nread-only: ${this.#locked}` : row.label.title;
      }
    }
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
