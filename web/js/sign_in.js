// Signing in to a server that requires a token: the token is kept in sessionStorage (this tab
// only, gone when the browser session ends; never localStorage, a cookie, a URL or the log),
// sent as {"op":"auth"} after each hello (so a reload or reconnect signs in again by itself) and
// as "Authorization: Bearer" on HTTP requests. A refused token is forgotten.

const TOKEN_KEY = 'safenav.token';

export const tokenStore = Object.freeze({
  get: () => sessionStorage.getItem(TOKEN_KEY) ?? '',
  set: (token) => sessionStorage.setItem(TOKEN_KEY, token),
  clear: () => sessionStorage.removeItem(TOKEN_KEY),
  /** Headers for fetch(): the bearer token when signed in. */
  headers: () => (tokenStore.get() ? { authorization: `Bearer ${tokenStore.get()}` } : {}),
});

export class SignIn {
  #conn;
  #access;
  #log;
  #onAuthorized;

  /** onAuthorized(authAck) loads what the hello left out for a stranger (parameters, map). */
  constructor(conn, access, log, onAuthorized) {
    this.#conn = conn;
    this.#access = access;
    this.#log = log;
    this.#onAuthorized = onAuthorized;
  }

  /** Presents the token; resolves '' when signed in, else the server's refusal. */
  async signIn(token) {
    try {
      const result = await this.#conn.request('auth', { token });
      tokenStore.set(token);
      this.#access.onAuth(result);
      this.#log('info', `signed in as ${this.#access.name} (${[...this.#access.roles].join(', ') || 'no role'})`);
      this.#onAuthorized(result);
      this.#conn.subscribe();
      return '';
    } catch (e) {
      tokenStore.clear();
      this.#log('error', `sign-in refused: ${e.message}`);
      return e.message;
    }
  }

  /** Forgets the token and reconnects as a stranger (a new session). */
  signOut() {
    tokenStore.clear();
    this.#log('info', 'signed out: reconnecting without a token');
    this.#conn.restart();
  }

  /** After a hello that requires auth: signs in with the tab's token if there is one. */
  async resume() {
    return tokenStore.get() ? this.signIn(tokenStore.get()) : null;
  }
}
