// Mission files in the format safenav-mission takes (server/mission/mission.cpp): YAML (or JSON)
// with `steps:` (goal / wait / params), the `goals:` shorthand, and top-level timeout,
// initial_pose, map. A small parser for the subset those files use (block maps and lists,
// flow maps {..} and lists [..], scalars, comments) and an emitter writing the same form.

const deg = (rad) => (rad * 180) / Math.PI;

function scalar(text, where) {
  const s = text.trim();
  if (s === '') return null;
  if ((s.startsWith('"') && s.endsWith('"')) || (s.startsWith("'") && s.endsWith("'"))) return s.slice(1, -1);
  if (/^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(s)) return Number(s);
  if (s === 'true' || s === 'false') return s === 'true';
  if (s === 'null' || s === '~') return null;
  if (s.startsWith('{') || s.startsWith('[')) return flow(s, where);
  return s;
}

/** Parses a flow collection: {a: 1, b: [2, 3]} or [1, 2]. */
function flow(text, where) {
  let i = 0;
  const ws = () => { while (i < text.length && /\s/.test(text[i])) i++; };
  const value = () => {
    ws();
    if (text[i] === '{') {
      i++;
      const o = {};
      ws();
      if (text[i] === '}') { i++; return o; }
      for (;;) {
        ws();
        const k = text.slice(i).match(/^("[^"]*"|'[^']*'|[^:,{}[\]]+):/);
        if (!k) throw new Error(`${where}: bad flow map near "${text.slice(i, i + 12)}"`);
        i += k[0].length;
        o[String(scalar(k[1], where))] = value();
        ws();
        if (text[i] === ',') { i++; continue; }
        if (text[i] === '}') { i++; return o; }
        throw new Error(`${where}: expected , or } in "${text}"`);
      }
    }
    if (text[i] === '[') {
      i++;
      const a = [];
      ws();
      if (text[i] === ']') { i++; return a; }
      for (;;) {
        a.push(value());
        ws();
        if (text[i] === ',') { i++; continue; }
        if (text[i] === ']') { i++; return a; }
        throw new Error(`${where}: expected , or ] in "${text}"`);
      }
    }
    const m = text.slice(i).match(/^("[^"]*"|'[^']*'|[^,{}[\]]*)/);
    i += m[0].length;
    return scalar(m[0], where);
  };
  const v = value();
  ws();
  if (i !== text.length) throw new Error(`${where}: unexpected "${text.slice(i)}"`);
  return v;
}

const stripComment = (line) => {
  let q = null;
  for (let i = 0; i < line.length; i++) {
    const c = line[i];
    if (q) { if (c === q) q = null; } else if (c === '"' || c === "'") q = c;
    else if (c === '#' && (i === 0 || /\s/.test(line[i - 1]))) return line.slice(0, i);
  }
  return line;
};

/** Parses the YAML subset into plain objects; throws Error with the line number. */
export function parseYaml(text) {
  const lines = [];
  String(text).split(/\r?\n/).forEach((raw, n) => {
    const l = stripComment(raw).replace(/\s+$/, '');
    if (l.trim() !== '' && l.trim() !== '---') lines.push({ indent: l.length - l.trimStart().length, text: l.trim(), n: n + 1 });
  });
  let pos = 0;
  const block = (indent) => {
    const first = lines[pos];
    if (!first || first.indent < indent) return null;
    if (first.text.startsWith('- ') || first.text === '-') {
      const list = [];
      while (pos < lines.length && lines[pos].indent === first.indent && (lines[pos].text.startsWith('- ') || lines[pos].text === '-')) {
        const line = lines[pos];
        const rest = line.text.slice(1).trim();
        if (rest === '') { pos++; list.push(block(first.indent + 1)); continue; }
        // "- key: value" opens a map whose keys are indented like "key".
        const inner = first.indent + (line.text.length - line.text.slice(1).trimStart().length);
        if (/^("[^"]*"|'[^']*'|[^{[][^:]*):(\s|$)/.test(rest)) {
          lines[pos] = { indent: inner, text: rest, n: line.n };
          list.push(map(inner));
        } else {
          pos++;
          list.push(scalar(rest, `line ${line.n}`));
        }
      }
      return list;
    }
    return map(first.indent);
  };
  const map = (indent) => {
    const o = {};
    while (pos < lines.length && lines[pos].indent === indent && !lines[pos].text.startsWith('- ')) {
      const line = lines[pos];
      const m = line.text.match(/^("[^"]*"|'[^']*'|[^:]+):(?:\s+(.*))?$/);
      if (!m) throw new Error(`line ${line.n}: expected "key: value", got "${line.text}"`);
      const key = String(scalar(m[1], `line ${line.n}`));
      pos++;
      if (m[2] !== undefined && m[2].trim() !== '') o[key] = scalar(m[2], `line ${line.n}`);
      else o[key] = lines[pos] && lines[pos].indent > indent ? block(lines[pos].indent)
        : lines[pos] && lines[pos].indent === indent && lines[pos].text.startsWith('- ') ? block(indent) : null;
    }
    if (pos < lines.length && lines[pos].indent > indent) throw new Error(`line ${lines[pos].n}: unexpected indentation`);
    return o;
  };
  const root = block(0);
  if (pos < lines.length) throw new Error(`line ${lines[pos].n}: unexpected "${lines[pos].text}"`);
  return root;
}

const num = (v, where) => {
  if (typeof v !== 'number' || !Number.isFinite(v)) throw new Error(`${where} must be a number`);
  return v;
};
const pose = (p, where) => {
  if (!p || typeof p !== 'object') throw new Error(`${where} must be a map with x, y (yaw)`);
  return { x: num(p.x, `${where}.x`), y: num(p.y, `${where}.y`), yaw: p.yaw === undefined ? 0 : num(p.yaw, `${where}.yaw`) };
};

/**
 * A mission file's text -> {goals: [{x, y, yaw, timeout?}], skipped: n (wait/params steps),
 * timeout?, initial_pose?, map?}. The same rules as the CLI's parser: one of goal/wait/params
 * per step, known top-level keys only, at least one step.
 */
export function parseMission(text) {
  let root;
  const trimmed = String(text).trim();
  if (trimmed.startsWith('{')) {
    try { root = JSON.parse(trimmed); } catch { root = parseYaml(text); }
  } else root = parseYaml(text);
  if (!root || typeof root !== 'object' || Array.isArray(root)) throw new Error("the mission must be a map with 'steps'");
  const out = { goals: [], skipped: 0 };
  for (const key of Object.keys(root)) {
    if (!['steps', 'goals', 'timeout', 'initial_pose', 'map'].includes(key)) throw new Error(`unknown key '${key}'`);
  }
  if (root.timeout !== undefined) out.timeout = num(root.timeout, 'timeout');
  if (root.initial_pose !== undefined) out.initial_pose = pose(root.initial_pose, 'initial_pose');
  if (root.map !== undefined) out.map = String(root.map);
  if (root.goals !== undefined) {
    if (!Array.isArray(root.goals)) throw new Error('goals must be a list');
    root.goals.forEach((g, i) => out.goals.push(pose(g, `goals[${i}]`)));
  }
  if (root.steps !== undefined) {
    if (!Array.isArray(root.steps)) throw new Error('steps must be a list');
    root.steps.forEach((s, i) => {
      const at = `steps[${i}]`;
      if (s && s.goal !== undefined) {
        const g = pose(s.goal, `${at}.goal`);
        if (s.timeout !== undefined) g.timeout = num(s.timeout, `${at}.timeout`);
        out.goals.push(g);
      } else if (s && (s.wait !== undefined || s.params !== undefined)) out.skipped++;
      else throw new Error(`${at} must have one of goal, wait, params`);
    });
  }
  if (out.goals.length + out.skipped === 0) throw new Error('the mission has no steps');
  return out;
}

const n = (v) => String(Number(v.toFixed(4)));

/** The goals as a mission file safenav-mission runs (steps of goals, yaw in radians). */
export function missionYaml(goals, { comment = '' } = {}) {
  const lines = [`# safenav mission${comment ? ': ' + comment : ''}`, '# yaw in radians; run with: safenav-mission --server URL this.yaml (or --offline)', 'steps:'];
  for (const g of goals) {
    lines.push(`  - goal: {x: ${n(g.x)}, y: ${n(g.y)}, yaw: ${n(g.yaw)}}  # ${deg(g.yaw).toFixed(0)} deg`);
    if (Number.isFinite(g.timeout)) lines.push(`    timeout: ${n(g.timeout)}`);
  }
  return `${lines.join('\n')}\n`;
}
