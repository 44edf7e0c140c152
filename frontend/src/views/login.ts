import { api, ApiError } from '../api';
import { h } from '../dom';
import { go, state } from '../app';

export function renderLogin(app: HTMLElement, next: string) {
  const input = h('input#token', { type: 'password', placeholder: 'your API token', autocomplete: 'current-password', required: true }) as HTMLInputElement;
  const err = h('div.error#login-error');
  const form = h(
    'form.login-card',
    {
      onsubmit: async (e: Event) => {
        e.preventDefault();
        err.textContent = '';
        try {
          await api.login(input.value.trim());
          state.user = await api.me();
          go(next.startsWith('#/login') ? '#/' : next);
        } catch (ex) {
          err.textContent = ex instanceof ApiError && (ex.status === 401 || ex.status === 403) ? 'This token was not accepted.' : `Sign-in failed: ${(ex as Error).message}`;
        }
      },
    },
    h('div.login-logo', '◍'),
    h('h1', 'sphlab'),
    h('p.muted', 'SPH simulations of brittle solids, impacts and fracture: the lab’s shared results.'),
    h('label', { for: 'token' }, 'Access token'),
    input,
    h('button.primary#login-submit', { type: 'submit' }, 'Sign in'),
    err,
    h('p.hint', 'Ask the lab admin for a token. It is exchanged for a session cookie; the token is not stored in the browser.'),
  );
  app.append(h('div.login-page', form));
  input.focus();
}
