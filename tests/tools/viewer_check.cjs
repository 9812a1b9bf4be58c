// Opens a report's viewer.html in Debian's chromium (headless, WebGL on SwiftShader, no network)
// through playwright-core, works its controls as a person would, and prints ONE JSON line:
//   {"ok", "ran": true, "checks": [{"name", "ok", "detail"}], "ready_ms", "report_mb",
//    "blocked_requests", "console_errors", "screenshots"}
// Exit 0: every check passed; 1: one failed; 2: it could not run ({"ran": false, "why_not"}).
// Usage: node tests/tools/viewer_check.cjs --html=DIR/viewer.html --out=DIR [--morph=LAYER:NAME]
//   [--sequence=LAYER] [--hide=LAYER] [--max-ready-ms=2000 (0: no limit)] [--report-dir=DIR --max-mb=20]
//   [--chromium=PATH]   (default: $FACEFIT_CHROMIUM, else /usr/bin/chromium)
'use strict';
const fs = require('fs');
const path = require('path');
const { pathToFileURL } = require('url');

const VIEWPORT = { width: 1000, height: 750 };
const OVERALL_TIMEOUT_MS = 60000;
const READY_TIMEOUT_MS = 20000;
const RENDER_TIMEOUT_MS = 5000;
// Everything that could reach another machine is cut: the routes below abort such requests, and
// chromium's own background traffic goes to a dead proxy and an unresolvable host.
const CHROMIUM_ARGS = [
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
  '--disable-background-networking',
  '--disable-component-update',
  '--proxy-server=http://127.0.0.1:9',
  '--host-resolver-rules=MAP * ~NOTFOUND',
  // Page compositing in software leaves SwiftShader's GPU process to WebGL alone; sharing it with
  // the compositor doubles the viewer's start (1.2-2 s instead of 0.6-1 s on 2 cores).
  '--disable-gpu-compositing',
];
const LOCAL_URL = /^(file|data|blob):/;

function parseArgs(argv) {
  const args = {};
  for (const arg of argv) {
    const match = /^--([a-z-]+)=(.*)$/s.exec(arg);
    if (!match) throw new Error(`unknown argument ${JSON.stringify(arg)}`);
    args[match[1]] = match[2];
  }
  return args;
}

function printAndExit(result, code) {
  process.stdout.write(`${JSON.stringify(result)}\n`, () => process.exit(code));
}

function cannotRun(why) {
  printAndExit({ ran: false, why_not: why }, 2);
}

function folderBytes(folder) {
  let total = 0;
  for (const entry of fs.readdirSync(folder, { withFileTypes: true })) {
    const full = path.join(folder, entry.name);
    total += entry.isDirectory() ? folderBytes(full) : fs.statSync(full).size;
  }
  return total;
}

// In the page: copies of the WebGL canvas (kept there, so no pixels travel to node) and the
// statistics the checks need.
function installPageHelpers() {
  const snapshots = {};
  // Pixels differ when a channel differs by more than this (of 255): not by rounding alone.
  const tolerance = 8;
  const differs = (a, i, b, j) =>
    Math.abs(a[i] - b[j]) > tolerance ||
    Math.abs(a[i + 1] - b[j + 1]) > tolerance ||
    Math.abs(a[i + 2] - b[j + 2]) > tolerance;
  const quantised = (d, i) => ((d[i] >> 3) << 10) | ((d[i + 1] >> 3) << 5) | (d[i + 2] >> 3);
  window.__viewerCheck = {
    snapshot(name) {
      const source = document.getElementById('facefit-canvas');
      const copy = document.createElement('canvas');
      copy.width = source.width;
      copy.height = source.height;
      const context = copy.getContext('2d', { willReadFrequently: true });
      context.drawImage(source, 0, 0);
      snapshots[name] = context.getImageData(0, 0, copy.width, copy.height);
    },
    // Share of pixels unlike the background (the commonest colour on the border) and the number
    // of distinct colours at 5 bits a channel.
    picture(name) {
      const { data, width, height } = snapshots[name];
      const border = new Map(); // Quantised colour -> [count, index of a pixel of it].
      const count = (x, y) => {
        const i = 4 * (y * width + x);
        const seen = border.get(quantised(data, i));
        if (seen) seen[0] += 1;
        else border.set(quantised(data, i), [1, i]);
      };
      for (let x = 0; x < width; x++) {
        count(x, 0);
        count(x, height - 1);
      }
      for (let y = 1; y < height - 1; y++) {
        count(0, y);
        count(width - 1, y);
      }
      const background = [...border.values()].reduce((best, seen) =>
        seen[0] > best[0] ? seen : best,
      )[1];
      const colours = new Set();
      let unlike = 0;
      for (let i = 0; i < data.length; i += 4) {
        colours.add(quantised(data, i));
        if (differs(data, i, data, background)) unlike += 1;
      }
      return {
        unlike: unlike / (width * height),
        colours: colours.size,
        background: Array.from(data.slice(background, background + 3)),
      };
    },
    // Share of the pixels inside `box` (whole canvas when null) that differ between two copies.
    changed(before, after, box) {
      const a = snapshots[before];
      const b = snapshots[after];
      const { x0, y0, x1, y1 } = box
        ? {
            x0: Math.floor(box.x0),
            y0: Math.floor(box.y0),
            x1: Math.ceil(box.x1),
            y1: Math.ceil(box.y1),
          }
        : { x0: 0, y0: 0, x1: a.width, y1: a.height };
      let changed = 0;
      for (let y = y0; y < y1; y++) {
        for (let x = x0; x < x1; x++) {
          const i = 4 * (y * a.width + x);
          if (differs(a.data, i, b.data, i)) changed += 1;
        }
      }
      return changed / Math.max(1, (x1 - x0) * (y1 - y0));
    },
  };
}

function unionBox(a, b) {
  if (!a || !b) return a || b;
  return {
    x0: Math.min(a.x0, b.x0),
    y0: Math.min(a.y0, b.y0),
    x1: Math.max(a.x1, b.x1),
    y1: Math.max(a.y1, b.y1),
  };
}

const percent = (fraction) => `${(100 * fraction).toFixed(2)} %`;
const boxText = (box) =>
  box ? `[${[box.x0, box.y0, box.x1, box.y1].map((v) => Math.round(v)).join(', ')}]` : 'none';

async function main() {
  let args;
  try {
    args = parseArgs(process.argv.slice(2));
    if (!args.html || !args.out) throw new Error('--html and --out are required');
    if (args.morph && !/^[^:]+:[^:]+$/.test(args.morph))
      throw new Error('--morph takes LAYER:NAME');
  } catch (error) {
    cannotRun(
      `${error.message}; usage: viewer_check.cjs --html=PATH/viewer.html --out=DIR [--morph=LAYER:NAME] ` +
        '[--sequence=LAYER] [--hide=LAYER] [--max-ready-ms=MS] [--report-dir=DIR --max-mb=MB] [--chromium=PATH]',
    );
    return;
  }
  let chromium;
  try {
    ({ chromium } = require('playwright-core'));
  } catch {
    cannotRun('playwright-core is not installed: run `npm ci` in tests/tools');
    return;
  }
  const executable = args.chromium || process.env.FACEFIT_CHROMIUM || '/usr/bin/chromium';
  try {
    fs.accessSync(executable, fs.constants.X_OK);
  } catch {
    cannotRun(
      `chromium not found at ${executable} (apt-get install chromium, or set FACEFIT_CHROMIUM)`,
    );
    return;
  }
  if (!fs.existsSync(args.html)) {
    cannotRun(`no such page ${args.html}`);
    return;
  }
  fs.mkdirSync(args.out, { recursive: true });

  const result = {
    ok: false,
    ran: true,
    checks: [],
    ready_ms: null,
    report_mb: null,
    blocked_requests: [],
    console_errors: [],
    screenshots: [],
  };
  let over = false; // Set at the timeout: whatever the abandoned run still reports is dropped.
  const check = (name, ok, detail) => {
    if (!over) result.checks.push({ name, ok: Boolean(ok), detail });
  };
  let step = 'launching chromium';
  let browser = null;

  const timeout = new Promise((resolve) => {
    setTimeout(() => resolve('timeout'), OVERALL_TIMEOUT_MS).unref();
  });
  const run = async () => {
    try {
      browser = await chromium.launch({
        executablePath: executable,
        headless: true,
        args: [
          ...CHROMIUM_ARGS,
          ...(process.getuid && process.getuid() === 0 ? ['--no-sandbox'] : []),
        ],
        timeout: 30000,
      });
    } catch (error) {
      return `chromium did not start: ${error.message.split('\n')[0]}`;
    }
    const context = await browser.newContext({ viewport: VIEWPORT, deviceScaleFactor: 1 });
    await context.route('**/*', (route) => {
      const url = route.request().url();
      if (LOCAL_URL.test(url)) return route.continue();
      result.blocked_requests.push(`blocked ${url}`);
      return route.abort('blockedbyclient');
    });

    // A chromium without WebGL 2 cannot judge the viewer: that is "could not run", not a failure.
    step = 'starting WebGL';
    const probe = await context.newPage();
    const renderer = await probe.evaluate(() => {
      const gl = document.createElement('canvas').getContext('webgl2');
      if (!gl) return null;
      gl.finish();
      const info = gl.getExtension('WEBGL_debug_renderer_info');
      return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
    });
    await probe.close();
    if (!renderer) return 'chromium started but has no WebGL 2';

    const page = await context.newPage();
    // Well inside the overall timeout, so a missing control fails its own check's step.
    page.setDefaultTimeout(10000);
    page.on('console', (message) => {
      if (message.type() === 'error') result.console_errors.push(message.text());
    });
    page.on('pageerror', (error) => result.console_errors.push(`page error: ${error.message}`));
    page.on('requestfailed', (request) => {
      const url = request.url();
      if (!result.blocked_requests.includes(`blocked ${url}`)) {
        result.blocked_requests.push(
          `failed ${url} (${request.failure() ? request.failure().errorText : 'unknown'})`,
        );
      }
    });
    const screenshot = async (name) => {
      const file = path.join(args.out, name);
      await page.screenshot({ path: file });
      result.screenshots.push(file);
    };
    const viewer = (body, arg) => page.evaluate(body, arg);
    // Does `action` and waits until the viewer has rendered after it (it renders on demand).
    const afterRender = async (what, action) => {
      const frames = await viewer(() => window.facefitViewer.frames);
      await action();
      await page
        .waitForFunction((before) => window.facefitViewer.frames > before, frames, {
          timeout: RENDER_TIMEOUT_MS,
          polling: 20,
        })
        .catch(() => {
          throw new Error(
            `the viewer did not render within ${RENDER_TIMEOUT_MS / 1000} s after ${what}`,
          );
        });
    };

    // Runs one check; a step that throws fails that check alone, and the next ones still run.
    const attempt = async (name, body) => {
      step = name;
      try {
        await body();
      } catch (error) {
        check(name, false, `failed: ${error.message.split('\n')[0]}`);
      }
    };
    // The selector of a control the page must have, or a readable failure when it has none.
    const control = async (selector) => {
      if ((await page.locator(selector).count()) === 0)
        throw new Error(`the page has no ${selector}`);
      return selector;
    };

    step = 'loading the page';
    const started = Date.now();
    await page.goto(pathToFileURL(path.resolve(args.html)).href, { timeout: READY_TIMEOUT_MS });
    const waitFor = (condition, ms) =>
      page.waitForFunction(condition, null, { timeout: Math.max(1, ms), polling: 50 }).then(
        () => true,
        () => false,
      );
    const isReady = () => window.facefitViewer && window.facefitViewer.ready;
    // An error ends the wait early; a layer left out still lets the rest load, so it gets a little
    // longer before the page counts as stuck.
    await waitFor(
      () =>
        window.facefitViewer && (window.facefitViewer.ready || window.facefitViewer.errors.length),
      READY_TIMEOUT_MS - (Date.now() - started),
    );
    const ready = await waitFor(isReady, Math.min(3000, READY_TIMEOUT_MS - (Date.now() - started)));
    const state = await viewer(() =>
      window.facefitViewer
        ? { errors: window.facefitViewer.errors, readyMs: window.facefitViewer.readyMs }
        : null,
    );
    const viewerErrors = state
      ? state.errors
      : ['window.facefitViewer is missing: the bundle did not run'];
    result.ready_ms = state && state.readyMs !== null ? Math.round(state.readyMs) : null;
    await screenshot('viewer_loaded.png');
    const loads =
      ready &&
      viewerErrors.length === 0 &&
      result.console_errors.length === 0 &&
      result.blocked_requests.length === 0;
    check(
      'loads',
      loads,
      [
        ready
          ? `ready after ${result.ready_ms} ms`
          : `not ready${viewerErrors.length ? '' : ` within ${READY_TIMEOUT_MS / 1000} s`}`,
        `${viewerErrors.length} viewer errors${viewerErrors.length ? `: ${viewerErrors.join(' | ')}` : ''}`,
        `${result.console_errors.length} console errors`,
        `${result.blocked_requests.length} blocked or failed requests`,
        `WebGL: ${renderer}`,
      ].join('; '),
    );
    if (!ready) return null;

    // 0: measured and printed, not judged (unit tests run on busy machines; the goal is checked
    // where the machine is the page's alone, e.g. .ci/run on the demo's views).
    const maxReadyMs = Number(args['max-ready-ms'] ?? 2000);
    check(
      'interactive_ms',
      maxReadyMs === 0 || result.ready_ms <= maxReadyMs,
      `ready_ms ${result.ready_ms} (${maxReadyMs === 0 ? 'no limit' : `limit ${maxReadyMs}`})`,
    );

    await viewer(installPageHelpers);
    await attempt('face_visible', async () => {
      await viewer(() => window.__viewerCheck.snapshot('loaded'));
      const picture = await viewer(() => window.__viewerCheck.picture('loaded'));
      check(
        'face_visible',
        picture.unlike >= 0.05 && picture.colours > 50,
        `${percent(picture.unlike)} of pixels unlike the background rgb(${picture.background.join(', ')}) ` +
          `(need >= 5 %), ${picture.colours} distinct colours (need > 50)`,
      );
    });

    if (args.hide) {
      const layer = args.hide;
      await attempt(`hide_${layer}`, async () => {
        const checkbox = await control(`#layer-${layer}-visible`);
        const box = await viewer((id) => window.facefitViewer.screenBox(id), layer);
        await viewer(() => window.__viewerCheck.snapshot('shown'));
        await afterRender(`unticking ${checkbox}`, () => page.click(checkbox));
        await viewer(() => window.__viewerCheck.snapshot('hidden'));
        const changed = box
          ? await viewer((b) => window.__viewerCheck.changed('shown', 'hidden', b), box)
          : 0;
        await screenshot(`viewer_hidden_${layer}.png`);
        await afterRender(`ticking ${checkbox}`, () => page.click(checkbox));
        check(
          `hide_${layer}`,
          box && changed >= 0.02,
          `unticking ${checkbox} changed ${percent(changed)} of the layer's box ${boxText(box)} (need >= 2 %)`,
        );
      });
    }

    await attempt('views', async () => {
      const views = await viewer(() =>
        window.FACEFIT_SCENE.views.map((v) => ({ name: v.name, eye: v.eye, target: v.target })),
      );
      const other = views.find((v) => v.name === 'profile') || views[views.length - 1];
      const button = await control(`#view-${other.name}`);
      const reset = await control('#view-reset');
      const camera = () => viewer(() => window.facefitViewer.camera());
      await viewer(() => window.__viewerCheck.snapshot('first_view'));
      const before = await camera();
      await afterRender(`clicking ${button}`, () => page.click(button));
      const moved = await camera();
      await viewer(() => window.__viewerCheck.snapshot('other_view'));
      const changed = await viewer(() =>
        window.__viewerCheck.changed('first_view', 'other_view', null),
      );
      await screenshot(`viewer_view_${other.name}.png`);
      const distance = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
      const travel =
        distance(moved.position, before.position) / distance(before.position, before.target);
      await afterRender(`clicking ${reset}`, () => page.click(reset));
      const back = await camera();
      const first = views[0];
      const resetError = distance(back.position, first.eye) / distance(first.eye, first.target);
      check(
        'views',
        travel > 0.1 && changed >= 0.02 && resetError <= 1e-6,
        `${button} moved the camera by ${percent(travel)} of its distance to the target (need > 10 %) ` +
          `and changed ${percent(changed)} of the canvas (need >= 2 %); ${reset} left the camera ` +
          `${resetError.toExponential(2)} (relative) from the first view's eye (need <= 1e-6)`,
      );
    });

    if (args.morph) {
      const [layer, name] = args.morph.split(':');
      await attempt(`morph_${layer}_${name}`, async () => {
        const slider = await control(`#morph-${layer}-${name}`);
        const morphBox = () =>
          viewer(([l, n]) => window.facefitViewer.morphBox(l, n), [layer, name]);
        const boxBefore = await morphBox();
        await viewer(() => window.__viewerCheck.snapshot('morph_0'));
        await afterRender(`moving ${slider} to 1`, () => page.fill(slider, '1'));
        const box = unionBox(boxBefore, await morphBox());
        await viewer(() => window.__viewerCheck.snapshot('morph_1'));
        const changed = box
          ? await viewer((b) => window.__viewerCheck.changed('morph_0', 'morph_1', b), box)
          : 0;
        await screenshot(`viewer_morph_${name}.png`);
        await afterRender(`moving ${slider} back to 0`, () => page.fill(slider, '0'));
        check(
          `morph_${layer}_${name}`,
          box && changed >= 0.02,
          `${slider} at 1 changed ${percent(changed)} of the moved vertices' box ${boxText(box)} (need >= 2 %)`,
        );
      });
    }

    if (args.sequence) {
      const layer = args.sequence;
      await attempt(`sequence_${layer}`, async () => {
        const slider = await control(`#seq-${layer}-frame`);
        const play = await control(`#seq-${layer}-play`);
        const label = () => page.textContent(`#seq-${layer}-label`);
        const value = () => page.inputValue(slider);
        const screenBox = () => viewer((id) => window.facefitViewer.screenBox(id), layer);
        const last = Number(await page.getAttribute(slider, 'max'));
        const boxFirst = await screenBox();
        const labelFirst = await label();
        await viewer(() => window.__viewerCheck.snapshot('sequence_first'));
        await afterRender(`moving ${slider} to ${last}`, () => page.fill(slider, String(last)));
        const box = unionBox(boxFirst, await screenBox());
        await viewer(() => window.__viewerCheck.snapshot('sequence_last'));
        const changed = box
          ? await viewer(
              (b) => window.__viewerCheck.changed('sequence_first', 'sequence_last', b),
              box,
            )
          : 0;
        const labelLast = await label();
        await screenshot('viewer_sequence_last.png');

        const startValue = await value();
        const playStarted = Date.now();
        await page.click(play);
        const advanced = await page
          .waitForFunction(
            ([s, v]) => document.querySelector(s).value !== v,
            [slider, startValue],
            {
              timeout: 2000,
              polling: 20,
            },
          )
          .then(
            () => Date.now() - playStarted,
            () => null,
          );
        const playingText = await page.textContent(play);
        await page.click(play);
        const stoppedAt = await value();
        await page.waitForTimeout(500);
        const stillAt = await value();
        const pausedText = await page.textContent(play);
        check(
          `sequence_${layer}`,
          box &&
            changed >= 0.005 &&
            labelLast !== labelFirst &&
            advanced !== null &&
            stoppedAt === stillAt,
          `${slider} at ${last} changed ${percent(changed)} of the layer's box ${boxText(box)} (need >= 0.5 %), ` +
            `label "${labelFirst}" -> "${labelLast}"; ${play} ("${playingText}") ` +
            (advanced !== null
              ? `advanced the frame after ${advanced} ms`
              : 'did not advance the frame within 2 s') +
            `; clicked again ("${pausedText}") it ${stoppedAt === stillAt ? 'stayed' : 'moved'} at ${stoppedAt} -> ${stillAt} over 0.5 s`,
        );
      });
    }
    return null;
  };

  // Measured up front: it needs no browser, and its check is added last, after the page's.
  let sizeCheck = null;
  if (args['report-dir']) {
    const maxMb = Number(args['max-mb'] || Infinity);
    try {
      result.report_mb = Number((folderBytes(args['report-dir']) / 1e6).toFixed(3));
      sizeCheck = {
        name: 'report_size',
        ok: result.report_mb <= maxMb,
        detail: `${args['report-dir']} holds ${result.report_mb} MB (${args['max-mb'] ? `limit ${maxMb} MB` : 'no --max-mb'})`,
      };
    } catch (error) {
      sizeCheck = {
        name: 'report_size',
        ok: false,
        detail: `cannot measure ${args['report-dir']}: ${error.message}`,
      };
    }
  }

  let failure = null;
  try {
    const running = run();
    running.catch(() => {}); // Past the timeout its failure (the browser closing) is expected.
    const outcome = await Promise.race([running, timeout]);
    if (outcome === 'timeout') {
      if (!browser) failure = `chromium did not start within ${OVERALL_TIMEOUT_MS / 1000} s`;
      else
        check('finished', false, `gave up after ${OVERALL_TIMEOUT_MS / 1000} s, during: ${step}`);
      over = true;
    } else if (outcome) {
      failure = outcome;
    }
  } catch (error) {
    if (!browser) failure = `chromium did not start: ${error.message}`;
    else check('finished', false, `failed during ${step}: ${error.message.split('\n')[0]}`);
  } finally {
    if (browser)
      await Promise.race([
        browser.close(),
        new Promise((resolve) => setTimeout(resolve, 10000).unref()),
      ]);
  }
  if (failure) {
    cannotRun(failure);
    return;
  }
  if (sizeCheck) result.checks.push(sizeCheck);
  result.ok = result.checks.length > 0 && result.checks.every((c) => c.ok);
  printAndExit(result, result.ok ? 0 : 1);
}

main();
