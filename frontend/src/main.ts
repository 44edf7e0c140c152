import './style.css';

import { api, setUnauthorizedHandler } from './api';
import { go, runCleanup, setRouter, state } from './app';
import { fill, h } from './dom';
import { closeStream } from './events';
import { renderDashboard } from './views/dashboard';
import { renderJob } from './views/job';
import { renderLogin } from './views/login';
import { renderNewJob } from './views/newjob';
import { renderStudies, renderStudy } from './views/study';

setUnauthorizedHandler(() => {
  state.user = null;
  if (!location.hash.startsWith('#/login')) {
    const next = encodeURIComponent(location.hash || '#/');
    location.hash = `#/login?next=${next}`;
  }
});

function topbar() {
  const bar = document.getElementById('topbar')!;
  const path = (location.hash || '#/').split('?')[0];
  const link = (href: string, label: string) => h('a', { href, class: path === href ? 'active' : '' }, label);
  fill(bar, 
    h('a.brand', { href: '#/' }, h('span.logo', '◍'), ' sphlab'),
    state.user ? h('nav', link('#/', 'Dashboard'), link('#/new', 'New job'), link('#/studies', 'Studies')) : null,
    h('div.spacer'),
    state.user
      ? h(
          'div.user',
          h('span#whoami', state.user.name, state.user.is_admin ? ' (admin)' : ''),
          h(
            'button.link#logout',
            {
              onclick: async () => {
                await api.logout().catch(() => {});
                state.user = null;
                go('#/login');
              },
            },
            'Sign out',
          ),
        )
      : null,
  );
}

async function route() {
  runCleanup();
  closeStream();
  const app = document.getElementById('app')!;
  fill(app, );
  const hash = location.hash || '#/';
  const [path, query] = hash.slice(1).split('?');
  const params = new URLSearchParams(query || '');
  if (path !== '/login' && !state.user) {
    try {
      state.user = await api.me();
    } catch {
      return; // the 401 handler sends the user to the sign-in page
    }
  }
  topbar();
  document.body.dataset.route = path;
  // a title per view (the job and study views add their names once loaded)
  const titles: Record<string, string> = { '/login': 'Sign in', '/new': 'New job', '/studies': 'Studies', '/': 'Dashboard' };
  document.title = `${titles[path] ?? (path.startsWith('/job/') ? 'Job' : path.startsWith('/study/') ? 'Study' : 'Dashboard')} · sphlab`;
  const m = path.match(/^\/job\/([^/]+)$/);
  if (path === '/login') renderLogin(app, params.get('next') || '#/');
  else if (path === '/new') renderNewJob(app, params);
  else if (m) renderJob(app, decodeURIComponent(m[1]), params);
  else if (path === '/studies') renderStudies(app);
  else if (path.match(/^\/study\/([^/]+)$/)) renderStudy(app, decodeURIComponent(path.split('/')[2]));
  else renderDashboard(app, params);
}

setRouter(route);
window.addEventListener('hashchange', route);
route();
