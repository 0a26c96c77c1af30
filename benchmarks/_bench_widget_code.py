"""Code the widget benchmark runs elsewhere: JavaScript in the page, Python in the kernel.

``bench_widget.py`` sends these strings to the browser (``page.evaluate``, init scripts)
or to the notebook's kernel (``lab.kernel_exec``); each says what it measures.
"""

#: Logs every WebGL buffer upload: (time, byte length, time the frame's draw calls ended).
UPLOAD_HOOK = r"""
(() => {
  const log = [];
  window.__uploads = log;
  for (const proto of [window.WebGL2RenderingContext, window.WebGLRenderingContext]) {
    if (!proto) continue;
    const bufferData = proto.prototype.bufferData;
    proto.prototype.bufferData = function (target, data, ...rest) {
      const entry = {t: performance.now(), bytes: data && data.byteLength, end: null};
      log.push(entry);
      // three.js uploads inside its render call; the microtask runs once that call has
      // returned, i.e. once every draw call of this frame has been issued.
      Promise.resolve().then(() => { entry.end = performance.now(); });
      return bufferData.call(this, target, data, ...rest);
    };
  }
})();
"""


#: Notes in the page's clock the first frame (checked every third) in which figures cover
#: at least 2% of the canvas, once ``window.__runAt`` (the cell's start) is set.
FIRST_VISIBLE_HOOK = r"""
(() => {
  let k = 0;
  const poll = () => {
    k += 1;
    const h = window.__humevo;
    if (window.__runAt !== undefined && window.__firstVisible === undefined && k % 3 === 0
        && h && h.canvas()) {
      const d = h.snapshot(48, 27); let n = 0;
      for (let i = 0; i < d.length; i += 4)
        if (Math.abs(d[i] - BG[0]) + Math.abs(d[i + 1] - BG[1]) + Math.abs(d[i + 2] - BG[2]) > 30)
          n += 1;
      if (n >= 0.02 * 48 * 27) window.__firstVisible = performance.now();
    }
    requestAnimationFrame(poll);
  };
  requestAnimationFrame(poll);
})();
"""


#: Resolves with ms from the click until the figure's cell (a drawing-buffer rectangle)
#: shows its selection: an orange mark (outline, or the whole body in older versions)
#: of at least ``gain`` more pixels than ``base``; or, with ``want`` false, until it is gone.
CLICK_JS = """([rect, base, gain, want]) => { window.__res = new Promise(resolve => {
  const c = window.__humevo.canvas(); let t0 = null;
  const scratch = document.createElement('canvas');
  scratch.width = rect[2]; scratch.height = rect[3];
  const g = scratch.getContext('2d', {willReadFrequently: true});
  const orange = () => {
    g.drawImage(c, rect[0], rect[1], rect[2], rect[3], 0, 0, rect[2], rect[3]);
    const d = g.getImageData(0, 0, rect[2], rect[3]).data; let n = 0;
    for (let i = 0; i < d.length; i += 4)
      if (d[i] > 200 && d[i + 1] > 70 && d[i + 1] < 170 && d[i + 2] < 60) n += 1;
    return n;
  };
  c.addEventListener('click', () => { t0 = performance.now(); }, {once: true, capture: true});
  const poll = () => {
    if (t0 !== null) {
      const n = orange(), hot = n >= base + gain;
      if (hot === want && (want || n <= base + gain / 4)) {
        resolve(performance.now() - t0); return; }
      if (performance.now() - t0 > 10000) { resolve(-1); return; }
    }
    requestAnimationFrame(poll);
  };
  poll();
}); }"""


#: Orange pixels in a drawing-buffer rectangle of the canvas.
ORANGE_JS = """(rect) => { const c = window.__humevo.canvas();
  const s = document.createElement('canvas'); s.width = rect[2]; s.height = rect[3];
  const g = s.getContext('2d', {willReadFrequently: true});
  g.drawImage(c, rect[0], rect[1], rect[2], rect[3], 0, 0, rect[2], rect[3]);
  const d = g.getImageData(0, 0, rect[2], rect[3]).data; let n = 0;
  for (let i = 0; i < d.length; i += 4)
    if (d[i] > 200 && d[i + 1] > 70 && d[i + 1] < 170 && d[i + 2] < 60) n += 1;
  return n; }"""


#: Marks the click on "Make next generation" in the page's clock.
ARM_JS = """() => { window.__t0 = null; window.__first = null;
  const button = [...document.querySelectorAll('button')]
      .find(b => b.textContent.includes('Make next generation'));
  button.addEventListener('click', () => { window.__t0 = performance.now();
                                           window.__mark = window.__uploads.length; },
                          {once: true, capture: true});
}"""


#: Resolves with {drawn, first} (ms after the click) once every size in ``want`` (a
#: multiset of byte lengths) has been uploaded after the click and its frame has ended.
DRAWN_JS = """([want, timeout]) => new Promise(resolve => {
  const t0 = window.__t0;
  const poll = () => {
    const need = new Map(want.map(([b, n]) => [b, n]));
    let last = null, first = null, missing = 0;
    const log = window.__uploads.slice(window.__mark);
    for (const e of log) {
      const n = need.get(e.bytes);
      if (n > 0 && e.end !== null) {
        need.set(e.bytes, n - 1);
        last = last === null ? e.end : Math.max(last, e.end);
        first = first === null ? e.end : Math.min(first, e.end);
      }
    }
    for (const n of need.values()) missing += n;
    if (missing === 0) { resolve({drawn: (last ?? t0) - t0, first: (first ?? t0) - t0}); return; }
    if (performance.now() - t0 > timeout) { resolve({drawn: -1, first: -1, missing}); return; }
    setTimeout(poll, 20);
  };
  poll();
})"""


#: Arms the page for one editor slider move: its pointer events and the uploads after it.
#: The move starts with the first pointer move with the button down (the handle moves);
#: the pointer's first move onto the handle (before the press) is noted too.
ARM_EDIT_JS = """() => { window.__t0 = null; window.__h0 = null;
  window.__mark = window.__uploads.length;
  document.addEventListener('pointermove', e => {
    if (window.__h0 === null) {
      window.__h0 = performance.now(); window.__mark = window.__uploads.length; }
    if (window.__t0 === null && (e.buttons & 1)) window.__t0 = performance.now();
  }, {capture: true});
}"""


#: [ms from the slider's first move, ms from the pointer's arrival on the handle] to the
#: end of the frame that uploaded the first re-meshed figure (its index buffer: the
#: largest of its three, > ``min_bytes``).
EDIT_DRAWN_JS = """([minBytes, timeout]) => new Promise(resolve => {
  const start = performance.now();
  const poll = () => {
    const t0 = window.__t0;
    if (t0 !== null) {
      for (const e of window.__uploads.slice(window.__mark)) {
        if (e.bytes >= minBytes && e.end !== null) {
          resolve([e.end - t0, e.end - window.__h0]); return; }
      }
    }
    if (performance.now() - start > timeout) { resolve([-1, -1]); return; }
    setTimeout(poll, 10);
  };
  poll();
})"""


#: Kernel side: the arrays each cell shows, to tell afterwards which ones were replaced.
ARRAYS_PY = """
def _bench_arrays(view):
    out = []
    for cell in view._cells:
        g = cell.geometry
        spin = getattr(cell, 'spin_geometry', None)  # the spin's lighter index, if any
        out.append((g.attributes['position'].array, g.attributes['normal'].array,
                    g.index.array, None if spin is None else spin.index.array))
    return out
_bench_before = _bench_arrays(evo.view)
"""


#: Kernel side: byte sizes of the buffers sent since ``_bench_before`` (new array objects).
SENT_PY = """
_bench_after = _bench_arrays(evo.view)
_bench_sent = []
for _i, _now in enumerate(_bench_after):
    _was = _bench_before[_i] if _i < len(_bench_before) else (None,) * 4
    _bench_sent += [int(a.nbytes) for a, b in zip(_now, _was) if a is not b and a is not None
                    and (a is not _now[3] or getattr(evo.view._cells[_i].spin, 'geometry', 0)
                         is evo.view._cells[_i].spin_geometry)]
print(evo.run.generation, _bench_sent)
"""


#: Kernel side, in the notebook's kernel: the widget's whole next generation (breeding,
#: meshing, quantizing, sending) against bare ``humevo.mesh`` of the same genomes and body
#: (the widget's prototype and pose), at preview resolution and, one process, at the voxel
#: sizes the view used. Alternating runs, medians of five.
KERNEL_PY = """
import json, statistics, time
import humevo
# the body the widget shows (prototype, pose), as the widget meshes it
_o = dict(getattr(getattr(evo, "display", None), "mesh_options", {}))
_w, _p, _d = [], [], []
for _ in range(5):
    evo.selected = [0]
    _t = time.perf_counter(); evo.next_generation(); _w.append(time.perf_counter() - _t)
    _g = evo.population
    _t = time.perf_counter(); humevo.mesh(_g, resolution="preview", **_o)
    _p.append(time.perf_counter() - _t)
    _levels = getattr(evo.view, "shown_levels", lambda: None)()
    if _levels is not None:
        from humevo.widgets._display import LEVELS
        _t = time.perf_counter()
        for _k in sorted(set(_levels)):
            humevo.mesh(_g[[i for i, k in enumerate(_levels) if k == _k]], resolution=LEVELS[_k],
                    **_o)
        _d.append(time.perf_counter() - _t)
_m = lambda v: round(1000 * statistics.median(v), 1) if v else None
try:
    from humevo.widgets._display import shared_pool
    _pool = shared_pool()._executor
    _workers = 0 if _pool is None else len(_pool._processes)
except ImportError:  # a version without the pool
    _workers = 0
print(json.dumps({"pool_workers": _workers, "widget_ms": _m(_w), "mesh_preview_ms": _m(_p),
                  "mesh_display_ms": _m(_d),
                  "ratio_preview": round(statistics.median(_w) / statistics.median(_p), 2),
                  "ratio_display": round(statistics.median(_w) / statistics.median(_d), 2)
                  if _d else None}))
"""


#: Kernel side: geometry bytes per figure shown, the spin's lighter index included
#: (sent with the figure or, in later versions, when the population first spins).
GEOMETRY_BYTES_PY = """
_cells = [c for c in evo.view._cells[:evo.view.count] if c.buffers is not None]
def _light_bytes(c):
    if getattr(c.buffers, 'spin', None) is not None:
        return c.buffers.spin.nbytes
    spin, light = getattr(c, 'spin', None), getattr(c, 'spin_geometry', None)
    if spin is not None and light is not None and spin.geometry is light:
        return light.index.array.nbytes
    return 0
print(sum(c.buffers.nbytes + _light_bytes(c) for c in _cells) / len(_cells))
"""


#: Frames drawn per second while spinning, timed by requestAnimationFrame: the frames
#: counted (canvas clears) between two reads of the canvas, the last of which waits until
#: every one of them has been drawn; nothing is read back in between (a read back each
#: frame makes the browser finish each frame before it starts the next).
FPS_JS = """async (seconds) => {
  const h = window.__humevo;
  await h.frame(); h.snapshot(8, 8);
  const start = performance.now(), clears = h.counts.clears;
  while (performance.now() - start < seconds * 1000) await h.frame();
  const frames = h.counts.clears - clears;
  h.snapshot(8, 8);
  return frames / ((performance.now() - start) / 1000);
}"""


#: Frames per second that differ from the one before, read back every frame.
DISTINCT_JS = """async (seconds) => {
  const start = performance.now();
  let distinct = 0, prev = null;
  while (performance.now() - start < seconds * 1000) {
    await window.__humevo.frame();
    const s = window.__humevo.snapshot(48, 27); let h = 0;
    for (let i = 0; i < s.length; i++) h = (h * 31 + s[i]) % 1000000007;
    if (h !== prev) distinct += 1;
    prev = h;
  }
  return distinct / ((performance.now() - start) / 1000);
}"""


#: With --drop-debug-log: the page's console.debug does nothing. pythreejs writes one line
#: per change it relays up the scene graph (some 400 per generation of 16 figures, 2,600
#: of 96), and Playwright, like DevTools when open, is sent every line; a browser with
#: neither pays much less for them. Off by default: the default run measures what the
#: harness sees.
DROP_DEBUG_JS = "console.debug = () => {};"


#: Counts the page's console.debug calls (added after DROP_DEBUG_JS, so it counts either
#: way): the changes pythreejs relayed up the scene graph, one line each.
COUNT_DEBUG_JS = """(() => { window.__debugLines = 0; const debug = console.debug;
  console.debug = function (...args) { window.__debugLines += 1; return debug.apply(this, args); };
})();"""
