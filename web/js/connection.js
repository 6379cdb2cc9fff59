// WebSocket link to the safenav server (API v1, subprotocol "safenav.v1"): reconnects with
// exponential backoff and jitter, reports its status, and turns requests into promises that
// settle on the server's ack or error with the same id.

export const Status = Object.freeze({
  CONNECTING: 'connecting', // first attempt, nothing heard yet
  CONNECTED: 'connected', // socket open and the server's hello received
  RECONNECTING: 'reconnecting', // lost; waiting for the next attempt
});

/** Error from a refused request; code is the server's (invalid_param, not_allowed, ...) or 'timeout'/'disconnected'. */
export class RequestError extends Error {
  constructor(code, message, op) {
    super(message);
    this.code = code;
    this.op = op;
  }
}

const tuning = Object.freeze({
  backoffFirstMs: 250, // first retry: fast, a restarting server is usually back within a second
  backoffMaxMs: 5000, // cap: an operator should never wait longer than this after the server returns
  requestTimeoutMs: 5000, // a request with no ack/error by then is reported as lost
  silenceTimeoutMs: 4000, // no message at all for this long while streaming: the link is dead (half-open TCP)
});

/**
 * Events: 'status' (detail {status, attempt, retryInMs}), 'message' (detail = the parsed message),
 * and one event per message type: 'hello', 'state', 'params', 'map', 'event', 'ack', 'error'.
 */
export class Connection extends EventTarget {
  #url;
  #ws = null;
  #status = Status.CONNECTING;
  #attempt = 0;
  #nextId = 1;
  #pending = new Map(); // id -> {resolve, reject, timer, op}
  #retryTimer = 0;
  #silenceTimer = 0;
  #streaming = false; // a state frame arrived on this socket: silence now means a dead link
  #subscribeHz;
  hello = null; // the server's hello on the current connection

  constructor(url, { subscribeHz = 20 } = {}) {
    super();
    this.#url = url;
    this.#subscribeHz = subscribeHz;
  }

  get status() {
    return this.#status;
  }

  get isOpen() {
    return this.#status === Status.CONNECTED && this.#ws?.readyState === WebSocket.OPEN;
  }

  start() {
    this.#open();
  }

  /** Sends {op, ...fields, id}; resolves with the ack's result, rejects with a RequestError. */
  request(op, fields = {}) {
    if (!this.isOpen) return Promise.reject(new RequestError('disconnected', 'not connected to the server', op));
    const id = this.#nextId++;
    return new Promise((resolve, reject) => {
      const timer = setTimeout(() => {
        this.#pending.delete(id);
        reject(new RequestError('timeout', `no answer from the server to "${op}" within ${tuning.requestTimeoutMs / 1000} s`, op));
      }, tuning.requestTimeoutMs);
      this.#pending.set(id, { resolve, reject, timer, op });
      this.#ws.send(JSON.stringify({ op, id, ...fields }));
    });
  }

  /** Asks for the state stream at this page's rate (after hello, or after signing in). */
  subscribe() {
    if (this.#ws?.readyState === WebSocket.OPEN) this.#ws.send(JSON.stringify({ op: 'subscribe', rate_hz: this.#subscribeHz }));
  }

  /** Drops the connection and opens a new one at once (a new session, e.g. after signing out). */
  restart() {
    const ws = this.#ws;
    if (ws) {
      this.#onClose(ws);
      ws.onclose = null;
      ws.close();
    }
    this.#attempt = 0;
    clearTimeout(this.#retryTimer);
    this.#open();
  }

  #open() {
    clearTimeout(this.#retryTimer);
    let ws;
    try {
      ws = new WebSocket(this.#url, 'safenav.v1');
    } catch (e) {
      this.#scheduleRetry();
      return;
    }
    this.#ws = ws;
    this.#streaming = false;
    ws.onmessage = (ev) => this.#onMessage(ev.data);
    ws.onclose = () => this.#onClose(ws);
    // A failed connect is followed by close; the retry is handled there.
    ws.onerror = () => {};
  }

  #onMessage(text) {
    let msg;
    try {
      msg = JSON.parse(text);
    } catch {
      this.#emit('event', { type: 'event', level: 'error', message: 'server sent a message that is not JSON', t: null });
      return;
    }
    if (msg === null || typeof msg !== 'object' || typeof msg.type !== 'string') return;
    this.#armSilenceWatchdog(msg.type === 'state');
    if (msg.type === 'hello') {
      this.hello = msg;
      this.#attempt = 0;
      this.#setStatus(Status.CONNECTED);
      // With a token file a stranger may not watch: subscribe after the auth ack (subscribe()).
      if (msg.auth_required !== true) this.subscribe();
    } else if ((msg.type === 'ack' || msg.type === 'error') && this.#pending.has(msg.id)) {
      const p = this.#pending.get(msg.id);
      this.#pending.delete(msg.id);
      clearTimeout(p.timer);
      if (msg.type === 'ack') p.resolve(msg.result ?? {});
      else p.reject(new RequestError(String(msg.code ?? 'error'), String(msg.message ?? 'refused'), p.op));
    }
    this.#emit(msg.type, msg);
  }

  #armSilenceWatchdog(isState) {
    if (isState) this.#streaming = true;
    if (!this.#streaming) return;
    clearTimeout(this.#silenceTimer);
    this.#silenceTimer = setTimeout(() => {
      this.#emit('event', { type: 'event', level: 'warn', message: `no data from the server for ${tuning.silenceTimeoutMs / 1000} s: reconnecting`, t: null });
      this.#ws?.close();
    }, tuning.silenceTimeoutMs);
  }

  #onClose(ws) {
    if (ws !== this.#ws) return;
    clearTimeout(this.#silenceTimer);
    this.#ws = null;
    this.hello = null;
    for (const [, p] of this.#pending) {
      clearTimeout(p.timer);
      p.reject(new RequestError('disconnected', 'connection lost before the server answered', p.op));
    }
    this.#pending.clear();
    this.#scheduleRetry();
  }

  #scheduleRetry() {
    const base = Math.min(tuning.backoffMaxMs, tuning.backoffFirstMs * 2 ** this.#attempt);
    const delay = Math.round(base * (0.5 + Math.random() / 2)); // jitter: many tabs do not retry in lockstep
    this.#attempt++;
    this.#setStatus(Status.RECONNECTING, delay);
    this.#retryTimer = setTimeout(() => this.#open(), delay);
  }

  #setStatus(status, retryInMs = 0) {
    this.#status = status;
    this.dispatchEvent(new CustomEvent('status', { detail: { status, attempt: this.#attempt, retryInMs } }));
  }

  #emit(type, msg) {
    this.dispatchEvent(new CustomEvent('message', { detail: msg }));
    this.dispatchEvent(new CustomEvent(type, { detail: msg }));
  }
}
