// The UI's link to `safenav --replay FILE`: the Foxglove WebSocket protocol (the only one the
// replay server speaks), presented to the rest of the UI with the events of Connection
// ('status', 'hello', 'map', 'state', 'event'), so the recorded run is drawn exactly like a
// live one. Adds 'playback' (detail {status, timeNs, speed, startNs, endNs}) and play / pause /
// seek / speed through the protocol's playback control (capability "rangedPlayback":
// PlaybackControlRequest opcode 0x03, PlaybackState opcode 0x05). Nothing reaches a robot:
// request() refuses every command.
import { Status, RequestError } from '../connection.js';
import { FrameAssembler, nsOf, logLevelOf } from './foxglove_frames.js';
import { gridToMapMeta } from './grid_image.js';

const decoder = new TextDecoder();
// The recording has a frame per control cycle (40 Hz); the page shows at most one per 45 ms,
// as the live UI's 20 Hz stream. Skipped frames are dropped before their JSON is parsed, and a
// scan is parsed only with a frame that is shown: a browser that parsed everything fell behind
// real time on a loaded machine, and its backlog starved the map's decoding.
const FRAME_TOPICS = new Set(['/tf', '/robot_pose', '/goal', '/scene', '/controller']);
const MIN_FRAME_GAP_NS = 45e6;
export const PlaybackStatus = Object.freeze({ 0: 'playing', 1: 'paused', 2: 'buffering', 3: 'ended' });

export class ReplayConnection extends EventTarget {
  #url;
  #ws = null;
  #status = Status.CONNECTING;
  #topics = new Map(); // subscription id -> topic (subscription id = channel id)
  #frames = new FrameAssembler(0);
  #requests = 0;
  #mapData = null;
  #skipUntilNs = 0; // frames stamped before this are not shown
  #scanBytes = null; // the newest /scan, unparsed // the drawn /map's cells: a seek re-sends the same map, which changes nothing
  hello = null;
  info = null; // serverInfo
  playback = { status: 'paused', timeNs: 0, speed: 1, startNs: 0, endNs: 0 };

  constructor(url) {
    super();
    this.#url = url;
  }

  get status() { return this.#status; }
  get isOpen() { return this.#status === Status.CONNECTED && this.#ws?.readyState === WebSocket.OPEN; }

  start() {
    const ws = new WebSocket(this.#url, ['foxglove.sdk.v1', 'foxglove.websocket.v1']);
    ws.binaryType = 'arraybuffer';
    this.#ws = ws;
    ws.onmessage = (e) => (typeof e.data === 'string' ? this.#onText(JSON.parse(e.data)) : this.#onBinary(new DataView(e.data)));
    ws.onclose = () => this.#setStatus(Status.RECONNECTING, { retryInMs: 0 });
  }

  /** A replay drives nothing: every command is refused here. */
  request(op) {
    return Promise.reject(new RequestError('not_allowed', 'this is a recording: nothing is sent to a robot', op));
  }

  play() { this.#control(0, this.playback.speed); }
  pause() { this.#control(1, this.playback.speed); }
  /** Seeks to timeNs [ns, absolute], keeping play or pause. */
  seek(timeNs) { this.#control(this.playback.status === 'playing' ? 0 : 1, this.playback.speed, timeNs); }
  setSpeed(speed) { this.#control(this.playback.status === 'playing' ? 0 : 1, speed); }

  #control(command, speed, seekNs = null) {
    if (!this.isOpen) return;
    const id = `ui-${++this.#requests}`;
    const idBytes = new TextEncoder().encode(id);
    const buf = new ArrayBuffer(1 + 1 + 4 + 1 + 8 + 4 + idBytes.length);
    const v = new DataView(buf);
    v.setUint8(0, 0x03);
    v.setUint8(1, command);
    v.setFloat32(2, speed, true);
    v.setUint8(6, seekNs === null ? 0 : 1);
    v.setBigUint64(7, BigInt(Math.max(0, Math.round(seekNs ?? 0))), true);
    v.setUint32(15, idBytes.length, true);
    new Uint8Array(buf, 19).set(idBytes);
    if (seekNs !== null) {
      this.#frames.reset();
      this.#skipUntilNs = 0; // the frame at the target is shown, wherever the last one was
      this.#scanBytes = null;
    }
    this.#ws.send(buf);
  }

  #setStatus(status, extra = {}) {
    this.#status = status;
    this.dispatchEvent(new CustomEvent('status', { detail: { status, attempt: 0, ...extra } }));
  }

  #emit(type, detail) {
    this.dispatchEvent(new CustomEvent(type, { detail }));
  }

  #onText(m) {
    if (m.op === 'serverInfo') {
      this.info = m;
      this.playback.startNs = nsOf(m.dataStartTime);
      this.playback.endNs = nsOf(m.dataEndTime);
      this.playback.timeNs = this.playback.startNs;
      this.#frames = new FrameAssembler(this.playback.startNs);
    } else if (m.op === 'advertise') {
      const subscriptions = m.channels.map((c) => ({ id: c.id, channelId: c.id }));
      for (const c of m.channels) this.#topics.set(c.id, c.topic);
      this.#ws.send(JSON.stringify({ op: 'subscribe', subscriptions }));
      this.hello = {
        type: 'hello', protocol: 1, server: this.info?.name ?? 'replay', session: 'replay', role: 'viewer',
        replay: this.info?.metadata?.replay ?? '', map: null, params_schema: [],
      };
      this.#setStatus(Status.CONNECTED);
      this.#emit('hello', this.hello);
      this.#emit('playback', { ...this.playback });
      // Play from the start: the answer (PlaybackState) tells the timeline the real status.
      this.#control(0, this.playback.speed);
    } else if (m.op === 'status') {
      this.#emit('event', { level: m.level >= 2 ? 'error' : m.level === 1 ? 'warn' : 'info', message: `replay: ${m.message}` });
    }
  }

  #onBinary(v) {
    const op = v.getUint8(0);
    if (op === 0x01) {
      const topic = this.#topics.get(v.getUint32(1, true));
      const logNs = Number(v.getBigUint64(5, true));
      const payload = new Uint8Array(v.buffer, v.byteOffset + 13, v.byteLength - 13);
      if (topic === '/scan') {
        this.#scanBytes = payload;
        return;
      }
      if (FRAME_TOPICS.has(topic) && logNs < this.#skipUntilNs) return;
      if (topic === '/controller') {
        this.#skipUntilNs = logNs + MIN_FRAME_GAP_NS;
        if (this.#scanBytes) this.#frames.push('/scan', JSON.parse(decoder.decode(this.#scanBytes)));
        this.#scanBytes = null;
      }
      this.#onMessage(topic, JSON.parse(decoder.decode(payload)));
    } else if (op === 0x02) {
      this.playback.timeNs = Number(v.getBigUint64(1, true));
      this.#emit('playback', { ...this.playback });
    } else if (op === 0x05) {
      this.playback.status = PlaybackStatus[v.getUint8(1)] ?? 'paused';
      this.playback.timeNs = Number(v.getBigUint64(2, true));
      this.playback.speed = v.getFloat32(10, true);
      this.#emit('playback', { ...this.playback, didSeek: v.getUint8(14) === 1 });
    }
  }

  async #onMessage(topic, body) {
    if (topic === '/map') {
      if (body.data === this.#mapData) return;
      this.#mapData = body.data;
      this.#emit('map', await gridToMapMeta(body));
    } else if (topic === '/events') {
      this.#emit('event', { level: logLevelOf(body.level), message: body.message, t: (nsOf(body.timestamp) - this.playback.startNs) / 1e9 });
    } else {
      const state = this.#frames.push(topic, body);
      if (state) this.#emit('state', state);
    }
  }
}
