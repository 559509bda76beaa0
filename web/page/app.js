// saic-web's page: the state from the event stream (/api/events: "state", then every change),
// drawn at most a few times a second. Nothing is fetched but this server's own files and API.
'use strict';

const model = {
  processes: new Map(), progress: [], marks: [], channel: null, codebooks: new Map(),
  results: new Map(), web: {}, connected: false,
};
const kMaxPoints = 3000;  // points kept in the chart
let dirty = true;
let chartDirty = true;

// --- the event stream ---------------------------------------------------------------------
function connect() {
  const events = new EventSource('/api/events');
  events.addEventListener('open', () => { model.connected = true; dirty = true; });
  events.addEventListener('error', () => { model.connected = false; dirty = true; });
  const on = (type, f) => events.addEventListener(type, (e) => {
    f(JSON.parse(e.data));
    dirty = true;
  });
  on('state', (s) => {
    model.processes = new Map(s.processes.map((p) => [p.name, p]));
    model.progress = s.progress.slice(-kMaxPoints);
    model.marks = s.marks;
    model.channel = s.channel;
    model.codebooks = new Map(s.codebooks.map((c) => [codebookKey(c), c]));
    model.results = new Map(s.results.map((r) => [resultKey(r), r]));
    model.web = s.web;
    chartDirty = true;
  });
  on('process', (p) => model.processes.set(p.name, p));
  on('progress', (p) => {
    model.progress.push(p);
    if (model.progress.length > kMaxPoints) model.progress.shift();
    chartDirty = true;
  });
  on('mark', (m) => { model.marks.push(m); chartDirty = true; });
  on('channel', (c) => { model.channel = c; });
  on('codebook', (c) => model.codebooks.set(codebookKey(c), c));
  on('result', (r) => model.results.set(resultKey(r), r));
  on('web', (w) => { model.web = w; });
}
const codebookKey = (c) => `${c.run}/${c.agent}/${c.scheme}/${c.bits}`;
const resultKey = (r) => `${r.run}/${r.scheme}/${r.bits}`;

// --- drawing ------------------------------------------------------------------------------
function el(tag, text, cls) {
  const e = document.createElement(tag);
  if (text !== undefined && text !== null) e.textContent = String(text);
  if (cls) e.className = cls;
  return e;
}
const fmt = (x, d = 0) => (x === null || x === undefined ? '-' : Number(x).toFixed(d));

function latestProgress() { return model.progress.length ? model.progress[model.progress.length - 1] : null; }

// The table's order (saic/dds/processes.h): environment, channel, the agents by id, the
// coordinator, then any other process by name, however their samples arrived.
const kRoleOrder = ['environment', 'channel', 'agent', 'coordinator'];
function byTableOrder(a, b) {
  const rank = (p) => (kRoleOrder.includes(p.role) ? kRoleOrder.indexOf(p.role) : kRoleOrder.length);
  return rank(a) - rank(b) || a.agent - b.agent || (a.name < b.name ? -1 : a.name > b.name ? 1 : 0);
}

function drawProcesses() {
  const body = document.querySelector('#processes tbody');
  body.replaceChildren();
  const last = latestProgress();
  for (const p of [...model.processes.values()].sort(byTableOrder)) {
    const tr = el('tr');
    tr.dataset.name = p.name;
    if (!p.alive) tr.className = 'lost';
    tr.append(el('td', p.name), el('td', p.role, 'text'), el('td', p.agent), el('td', p.pid));
    const state = el('td');
    state.append(el('span', p.state), ' ');
    if (!p.alive) state.append(el('span', p.state === 'done' ? 'exited' : 'lost', p.state === 'done' ? 'badge gone' : 'badge lost'));
    else if (p.restarts > 0) state.append(el('span', `restarted ${p.restarts}x`, 'badge restarted'));
    tr.append(state, el('td', p.phase), el('td', p.kind, 'text'), el('td', p.episode),
      el('td', fmt(p.ticks_per_s)));
    tr.append(el('td', fmt(p.lane_steps_per_s)));
    tr.append(el('td', p.checkpoint === null ? '-' : p.checkpoint), el('td', p.bits === null ? '-' : p.bits));
    const drops = Object.entries(p.drops).map(([k, v]) => `${k}=${v}`).join(',');
    tr.append(el('td', drops || '-', 'text'), el('td', p.detail, 'detail'));
    body.append(tr);
  }
  const now = document.getElementById('phase-now');
  now.textContent = last ? `run ${last.run}, phase ${last.phase} (${last.kind}, ${last.scheme}, B = ${last.bits}): ` +
    `${last.episodes_done} of ${last.episodes} episodes` : '';
  const c = document.getElementById('connection');
  c.textContent = model.connected ? 'live' : 'disconnected';
  c.className = model.connected ? 'badge' : 'badge lost';
}

// Vertical lines for the marks (phase boundaries, rate changes, width switches).
const markPlugin = {
  id: 'saicMarks',
  afterDatasetsDraw(chart) {
    const x = chart.scales.x, area = chart.chartArea, ctx = chart.ctx;
    ctx.save();
    ctx.font = '10px sans-serif';
    let row = 0;
    for (const m of model.marks) {
      if (m.type !== 'phase' && m.type !== 'rate' && m.type !== 'width') continue;
      const px = x.getPixelForValue(m.t);
      if (px < area.left || px > area.right) continue;
      ctx.strokeStyle = m.type === 'phase' ? '#888' : m.type === 'rate' ? '#c33' : '#36c';
      ctx.setLineDash(m.type === 'width' ? [4, 3] : []);
      ctx.beginPath(); ctx.moveTo(px, area.top); ctx.lineTo(px, area.bottom); ctx.stroke();
      ctx.fillStyle = ctx.strokeStyle;
      const label = m.type === 'phase' ? `phase ${m.phase} ${m.kind}` :
        m.type === 'rate' ? `C = ${m.budget}${perSender(m.sender_budgets)} (tick ${m.from_tick})` : `${m.process} B = ${m.bits}`;
      // Labels in four rows, so that marks close together stay readable.
      const y = area.top + 10 + 12 * (row++ % 4);
      ctx.fillText(label, px + 3, y);
    }
    ctx.restore();
  },
};

let chart = null;
function makeChart() {
  if (typeof Chart === 'undefined') return null;  // no Chart.js installed: no chart
  return new Chart(document.getElementById('chart'), {
    type: 'line',
    data: { datasets: [
      { label: 'return (moving average)', data: [], borderColor: '#2a7', yAxisID: 'y',
        pointRadius: 0, borderWidth: 1.5, spanGaps: false },
      { label: 'lane-steps/s', data: [], borderColor: '#36c', yAxisID: 'speed',
        pointRadius: 0, borderWidth: 1 },
    ] },
    options: {
      animation: false, parsing: false, normalized: true, maintainAspectRatio: false,
      scales: {
        x: { type: 'linear', title: { display: true, text: 'seconds since saic-web started' } },
        y: { position: 'left', title: { display: true, text: 'return' } },
        speed: { position: 'right', grid: { drawOnChartArea: false }, title: { display: true, text: 'lane-steps/s' } },
      },
      plugins: { legend: { position: 'bottom' } },
    },
    plugins: [markPlugin],
  });
}

function drawChart() {
  if (!chart) chart = makeChart();
  if (!chart) return;
  // The return of each phase is its own line: a gap (null) where a phase begins.
  const ret = [], speed = [];
  let phase = null;
  for (const p of model.progress) {
    if (phase !== null && p.phase !== phase) ret.push({ x: p.t, y: null });
    phase = p.phase;
    ret.push({ x: p.t, y: p.return_average });
    speed.push({ x: p.t, y: p.lane_steps_per_s });
  }
  chart.data.datasets[0].data = ret;
  chart.data.datasets[1].data = speed;
  chart.update('none');
}

// ' (per sender 2, 1, 2)' when the senders' budgets differ, '' when they are one budget.
function perSender(budgets) {
  if (!budgets || budgets.every((b) => b === budgets[0])) return '';
  return ` (per sender ${budgets.join(', ')})`;
}

// The sender selector: 'all', then one entry per agent of the run (from the channel's budgets).
function drawAgentSelector(c) {
  const select = document.getElementById('set-agent');
  const agents = c && c.sender_budgets ? c.sender_budgets.length : 0;
  if (select.options.length === agents + 1) return;
  const chosen = select.value;
  select.replaceChildren(el('option', 'all'));
  select.options[0].value = '0';
  for (let i = 1; i <= agents; ++i) {
    const o = el('option', `agent ${i}`);
    o.value = String(i);
    select.append(o);
  }
  select.value = Number(chosen) <= agents ? chosen : '0';
}

function drawChannel() {
  const box = document.getElementById('channel-state');
  box.replaceChildren();
  const c = model.channel;
  drawAgentSelector(c);
  if (!c) { box.textContent = 'no channel statistics yet'; return; }
  const rows = [
    ['in effect', `budget C = ${c.budget} bits${perSender(c.sender_budgets)}, erasure ${c.erasure}, flip ${c.flip}` +
      ` (settings version ${c.settings_version}, from tick ${c.settings_tick})`],
    ['phase, tick', `${c.phase}, ${c.tick}`],
    ['counts', `messages ${c.messages}, bits ${c.bits}, truncated ${c.truncated}, erased ${c.erased}, flipped bits ${c.flipped_bits}`],
    ['per second', `messages ${fmt(c.messages_per_s)}, bits ${fmt(c.bits_per_s)}, truncated ${fmt(c.truncated_per_s)}, ` +
      `erased ${fmt(c.erased_per_s)}, flipped ${fmt(c.flipped_bits_per_s)}`],
  ];
  const t = el('table');
  for (const [k, v] of rows) {
    const tr = el('tr');
    tr.append(el('td', k), el('td', v, 'text'));
    t.append(tr);
  }
  box.append(t);
  document.getElementById('token-label').hidden = !model.web.token_required;
}

// 2^B colours, far apart in hue.
function colour(code, bits) {
  const n = 1 << bits;
  return `hsl(${Math.round((360 * code) / n)}, 65%, ${bits > 3 && code % 2 ? 35 : 48}%)`;
}

function drawCodebooks() {
  const box = document.getElementById('codebooks');
  box.replaceChildren();
  // Of each agent, the newest run's codebooks, by width.
  const byAgent = new Map();
  for (const c of model.codebooks.values()) {
    const a = byAgent.get(c.agent) || [];
    a.push(c);
    byAgent.set(c.agent, a);
  }
  for (const [agent, books] of [...byAgent.entries()].sort((a, b) => a[0] - b[0])) {
    const run = Math.max(...books.map((b) => b.run));
    const inUse = model.processes.get(`agent${agent}`);
    const group = el('div', null, 'agent-maps');
    group.append(el('h3', `agent ${agent}` + (inUse && inUse.bits !== null ? ` (B = ${inUse.bits} in use)` : '')));
    const maps = el('div', null, 'maps');
    for (const b of books.filter((x) => x.run === run).sort((x, y) => x.bits - y.bits)) {
      const m = el('div', null, 'map');
      m.dataset.agent = agent;
      m.dataset.bits = b.bits;
      if (inUse && inUse.bits === b.bits) m.classList.add('in-use');
      m.append(el('div', `${b.scheme}, B = ${b.bits} (v${b.version})`, 'map-title'));
      const grid = el('div', null, 'grid');
      grid.style.gridTemplateColumns = `repeat(${b.grid}, 16px)`;
      for (let y = b.grid - 1; y >= 0; --y) {
        for (let x = 0; x < b.grid; ++x) {
          const k = x + b.grid * y;
          const cell = el('div', k === b.goal - 1 ? 'G' : b.codes[k], 'cell');
          cell.style.background = colour(b.codes[k], b.bits);
          cell.title = `cell ${k + 1}: code ${b.codes[k]}`;
          grid.append(cell);
        }
      }
      m.append(grid);
      maps.append(m);
    }
    group.append(maps);
    box.append(group);
  }
  if (!byAgent.size) box.textContent = 'no codebooks yet';
}

function drawResults() {
  const body = document.querySelector('#results tbody');
  body.replaceChildren();
  const rows = [...model.results.values()].sort((a, b) => a.run - b.run || a.scheme.localeCompare(b.scheme) || a.bits - b.bits);
  for (const r of rows) {
    const tr = el('tr');
    tr.append(el('td', r.run), el('td', r.scheme, 'text'), el('td', r.bits), el('td', fmt(r.objective, 9)),
      el('td', fmt(r.optimum, 9)), el('td', fmt(r.normalized, 6)), el('td', r.is_run_result ? "the run's result" : '', 'text'));
    body.append(tr);
  }
}

function drawWeb() {
  const w = model.web;
  const drops = Object.entries(w.drops || {}).map(([k, v]) => `${k}=${v}`).join(', ') || 'none';
  document.getElementById('web-state').textContent =
    `saic-web: ${w.streams} of ${w.max_streams} event streams open, ${w.streams_refused} refused; samples dropped: ${drops}`;
}

function draw() {
  if (dirty) {
    dirty = false;
    drawProcesses(); drawChannel(); drawCodebooks(); drawResults(); drawWeb();
  }
  if (chartDirty) { chartDirty = false; drawChart(); }
}

// --- the channel control ----------------------------------------------------------------
async function applyChannel(ev) {
  ev.preventDefault();
  const answer = document.getElementById('channel-answer');
  const body = {
    bits: Number(document.getElementById('set-bits').value),
    erasure: Number(document.getElementById('set-erasure').value),
    flip: Number(document.getElementById('set-flip').value),
  };
  const agent = Number(document.getElementById('set-agent').value);
  if (agent > 0) body.agent = agent;
  const headers = { 'Content-Type': 'application/json' };
  const token = document.getElementById('set-token').value;
  if (token) headers.Authorization = `Bearer ${token}`;
  answer.className = '';
  answer.textContent = 'sending...';
  try {
    const res = await fetch('/api/channel', { method: 'POST', headers, body: JSON.stringify(body) });
    const out = await res.json();
    if (res.ok) {
      answer.textContent = `applied: version ${out.version}, budget ${out.budget} bits${perSender(out.sender_budgets)} from tick ${out.from_tick}`;
    } else {
      answer.className = 'error';
      answer.textContent = `refused (${res.status}): ${out.error}`;
    }
  } catch (e) {
    answer.className = 'error';
    answer.textContent = `no answer: ${e}`;
  }
}

document.getElementById('channel-form').addEventListener('submit', applyChannel);
window.saicModel = model;
Object.defineProperty(window, 'saicChart', { get: () => chart });
connect();
setInterval(draw, 500);
