// The report pages in a real browser (issue 17): Debian's headless Chromium driven by
// playwright-core (from clients/report's npm lock) loads the page `servotune report` wrote for a
// bundled example designed by `servotune design ... --local` (or servotune-sim for ILC), with
// every request outside file:// blocked, and checks from the page's DOM and JS state that each
// expected figure exists with the expected series and points (expected from the result and
// request files, by this script), that no JS error was logged and nothing was fetched, that
// frequency axes are logarithmic, that hovering shows a read-out and zooming redraws from the
// full data, and that a screenshot of a plot is not blank.
//
//   node browser_test.js --case NAME --bin BUILD/bin --examples deploy/examples --work DIR
"use strict";

const assert = require("assert");
const { spawnSync } = require("child_process");
const fs = require("fs");
const path = require("path");
const zlib = require("zlib");
const { chromium } = require("playwright-core");

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].slice(2)] = process.argv[i + 1];
const bin = args.bin, examples = args.examples;
const work = fs.mkdtempSync(path.join(args.work || "/tmp", "report-browser-" + args.case + "-"));

function run(program, argv) {
  const r = spawnSync(path.join(bin, program), argv, { encoding: "utf8" });
  if (r.status !== 0 && r.status !== 3) {  // 3: an infeasible design still writes its result
    throw new Error(program + " " + argv.join(" ") + " exited " + r.status + ": " + r.stderr);
  }
  return r;
}
const timing = {};
const readJson = (p) => JSON.parse(fs.readFileSync(p, "utf8"));
const example = (name) => path.join(examples, name);

// ---- expected figures, from the files ------------------------------------------------------

// Grid points of an increasing grid in [lo, hi).
const countIn = (f, lo, hi) => f.filter((v) => v >= lo && v < hi).length;
// The Gershgorin band series: at most `max` circles of 49 points and a gap each, over n points.
function bandPoints(n, max) {
  const stride = Math.max(1, Math.ceil(n / max));
  return Math.ceil(n / stride) * 50;
}

function expectPeakFilter(result, request, withRequest) {
  const K = result.predicted_error_spectrum.freq_hz.length;
  const f = result.predicted_error_spectrum.freq_hz;
  const figures = {};
  for (const a of result.axes) {
    const band = countIn(f, a.gershgorin_band_lower_hz, a.gershgorin_band_upper_hz);
    figures["nyquist-" + a.name] = withRequest
      ? [1, K, K, 241, bandPoints(band, 60), bandPoints(band, 60)] : null;
    figures["sensitivity-" + a.name] = withRequest ? [K, K] : null;
    figures["error-" + a.name] = withRequest ? [K, K] : [K];
  }
  figures["filters-bode"] = result.axes.flatMap(() => [K, K]);
  if (withRequest) assert.strictEqual(request.plant.freq_hz.length, K);
  return figures;
}

function expectResonant(result) {
  const K = result.freq_hz.length, C = result.cases.length;
  const twice = Array(2 * C).fill(K);
  return { error: twice, stroke: twice, modulus: twice, "filters-bode": [K, K, K, K] };
}

function expectModeShape(result, request) {
  const f = request.plant.freq_hz, K = f.length;
  const r = request.controller.outputs;
  const n = request.side === "OUTPUT" ? request.plant.outputs : request.plant.inputs;
  const figures = { loci: [1, ...Array(3 * r).fill(K), 241] };
  result.modes.forEach((m, i) => {
    const w = f.filter((v) => v >= m.frequency_hz / 1.6 && v <= m.frequency_hz * 1.6).length;
    figures["columns-mode" + (i + 1)] = Array(2 * n).fill(w);
  });
  figures["notches-bode"] = result.modes.flatMap(() => [K, K]);
  return figures;
}

function expectAnalysis(result, request) {
  const K = request.plant.freq_hz.length, n = request.plant.outputs;
  const figures = {};
  result.loops.forEach((loop, l) => {
    figures["bode-" + (l + 1)] = [K, K];
    const fc = loop.margins.gain_crossover_hz;
    const band = countIn(request.plant.freq_hz, fc / 2, 2 * fc);
    figures["nyquist-" + (l + 1)] = [1, K, 241, bandPoints(band, 60)];
  });
  figures.rga = Array(n * n).fill(K);
  figures.loci = [1, ...Array(result.loci.count).fill(K), 241];
  figures.interaction = [K];
  return figures;
}

function expectIlcRun(run) {
  const T = run.trials.length, O = run.outputs.length;
  const N = run.first_trial_error.cols;
  return {
    rms: Array(2 * O).fill(T),
    "error-traces": Array(2 * O).fill(N),
    parameters: Array(run.trials[T - 1].theta.length).fill(T),
  };
}

// ---- the page ------------------------------------------------------------------------------

// A PNG's pixels (8-bit RGB or RGBA, not interlaced), by zlib and the five scanline filters.
function decodePng(buffer) {
  let at = 8, width = 0, height = 0, type = 0;
  const idat = [];
  while (at < buffer.length) {
    const length = buffer.readUInt32BE(at), kind = buffer.toString("ascii", at + 4, at + 8);
    const body = buffer.subarray(at + 8, at + 8 + length);
    if (kind === "IHDR") {
      width = body.readUInt32BE(0); height = body.readUInt32BE(4); type = body[9];
      assert.strictEqual(body[8], 8, "bit depth");
    } else if (kind === "IDAT") {
      idat.push(body);
    }
    at += 12 + length;
  }
  const channels = type === 6 ? 4 : 3;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels, out = Buffer.alloc(height * stride);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (stride + 1)];
    for (let x = 0; x < stride; ++x) {
      const v = raw[y * (stride + 1) + 1 + x];
      const a = x >= channels ? out[y * stride + x - channels] : 0;
      const b = y > 0 ? out[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? out[(y - 1) * stride + x - channels] : 0;
      let p = 0;
      if (filter === 1) p = a;
      else if (filter === 2) p = b;
      else if (filter === 3) p = (a + b) >> 1;
      else if (filter === 4) {
        const pa = Math.abs(b - c), pb = Math.abs(a - c), pc = Math.abs(a + b - 2 * c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[y * stride + x] = (v + p) & 0xff;
    }
  }
  return { width, height, channels, pixels: out };
}

// Not blank: a good share of non-white pixels and more than a handful of colours.
function assertNotBlank(png, what) {
  const { pixels, channels } = decodePng(png);
  const colours = new Set();
  let ink = 0, total = 0;
  for (let i = 0; i < pixels.length; i += channels) {
    const r = pixels[i], g = pixels[i + 1], b = pixels[i + 2];
    colours.add((r << 16) | (g << 8) | b);
    if (r < 235 || g < 235 || b < 235) ++ink;
    ++total;
  }
  assert.ok(ink / total > 0.01, what + ": only " + (100 * ink / total).toFixed(2) + " % ink");
  assert.ok(colours.size > 8, what + ": " + colours.size + " colours");
}

async function openPage(browser, file) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  const problems = [], fetched = [];
  page.on("pageerror", (e) => problems.push("page error: " + e.message));
  page.on("console", (m) => { if (m.type() === "error") problems.push("console: " + m.text()); });
  await page.route("**/*", (route) => {
    const url = route.request().url();
    if (url.startsWith("file:") || url.startsWith("data:") || url.startsWith("blob:")) {
      return route.continue();
    }
    fetched.push(url);
    return route.abort();
  });
  await page.goto("file://" + file);
  await page.waitForFunction(() => window.servotuneReport && window.servotuneReport.ready,
                             null, { timeout: 60000 });
  return { page, problems, fetched };
}

async function checkPage(browser, file, expected, result) {
  const t0 = Date.now();
  const { page, problems, fetched } = await openPage(browser, file);
  timing.load = Date.now() - t0;
  const state = await page.evaluate(() => window.servotuneReport);
  assert.deepStrictEqual(state.errors, [], "JS errors");
  for (const [id, points] of Object.entries(expected)) {
    const figure = state.figures.find((f) => f.id === id);
    assert.ok(figure, "figure " + id + " exists");
    if (points === null) {
      assert.ok(figure.missing, id + " says why it is missing");
      const text = await page.textContent("#fig-" + id + " .absent");
      assert.ok(text.includes("--request"), id + ": " + text);
      continue;
    }
    assert.strictEqual(figure.missing, "", id + " is drawn");
    assert.ok(figure.drawn, id + " was drawn");
    assert.deepStrictEqual(figure.series.map((s) => s.points), points, id + " series points");
    const traces = await page.evaluate((fid) => {
      const gd = document.querySelector("#fig-" + fid + " .plot");
      return { count: gd.data.length, drawn: gd.data.map((t) => t.x.length),
               xtype: gd._fullLayout.xaxis.type, xlabel: gd._fullLayout.xaxis.title.text };
    }, id);
    assert.strictEqual(traces.count, points.length, id + " traces");
    traces.drawn.forEach((d, i) => assert.ok(d > 0 && d <= points[i], id + " trace " + i));
    if (traces.xlabel.startsWith("Frequency")) assert.strictEqual(traces.xtype, "log", id);
  }
  // The outcome at the top, with one row per headline figure.
  assert.ok(await page.$("#outcome"), "the outcome section");
  const metrics = (result.outcome && result.outcome.metrics) || [];
  if (metrics.length) {
    assert.strictEqual(await page.locator("#metrics tbody tr").count(), metrics.length, "metrics");
  }
  // Hover: a read-out appears over the first drawn plot.
  const first = Object.keys(expected).find((id) => expected[id] !== null);
  const drag = page.locator("#fig-" + first + " .nsewdrag").first();
  await drag.scrollIntoViewIfNeeded();
  const box = await drag.boundingBox();
  await page.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.5);
  await page.mouse.move(box.x + box.width * 0.52, box.y + box.height * 0.5);
  await page.waitForSelector("#fig-" + first + " .hoverlayer .hovertext", { timeout: 5000 });
  // A screenshot of that plot is not blank.
  const shot = await page.locator("#fig-" + first + " .plot").screenshot();
  assertNotBlank(shot, first + " screenshot");
  await checkZoom(page, state, expected);
  assert.deepStrictEqual(problems, [], "console and page errors");
  assert.deepStrictEqual(fetched, [], "the page fetched nothing");
  await page.close();
}

// Zoom a figure on frequency to a tenth of its decades: it is redrawn from the full data, every
// point in the new range drawn (or that range decimated again).
async function checkZoom(page, state, expected) {
  const id = Object.keys(expected).find((fid) => {
    const f = state.figures.find((g) => g.id === fid);
    return expected[fid] !== null && f && /^(error|sensitivity|rga|bode|filters|modulus|rms)/.test(fid);
  });
  if (!id) return;
  const result = await page.evaluate(async (fid) => {
    const gd = document.querySelector("#fig-" + fid + " .plot");
    const entry = window.servotuneReport.figures.find((f) => f.id === fid);
    const full = entry.series[0].points;
    const log = gd._fullLayout.xaxis.type === "log";
    const r = gd._fullLayout.xaxis.range;  // log10 units on a log axis
    const lo = r[0] + 0.45 * (r[1] - r[0]), hi = r[0] + 0.55 * (r[1] - r[0]);
    await Plotly.relayout(gd, { "xaxis.range": [lo, hi] });
    await new Promise((resolve) => setTimeout(resolve, 100));
    const value = (v) => (log ? Math.pow(10, v) : v);
    return { full, drawn: gd.data[0].x.length, lo: value(lo), hi: value(hi),
             xs: Array.from(gd.data[0].x) };
  }, id);
  assert.ok(result.drawn > 0, id + " drawn after the zoom");
  const inside = result.xs.filter((x) => x >= result.lo && x <= result.hi).length;
  assert.ok(inside > 0, id + ": points inside the zoomed range");
  assert.ok(result.drawn <= result.full, id);
}

// ---- cases ---------------------------------------------------------------------------------

async function designCase(browser, plugin, expect, withRequest = true) {
  const request = example(plugin + "_request.json");
  const result = path.join(work, plugin + ".json");
  const html = path.join(work, plugin + ".html");
  const t0 = Date.now();
  run("servotune", ["design", plugin, "--local", "--request", request, "--out", result]);
  const t1 = Date.now();
  run("servotune", ["report", result, ...(withRequest ? ["--request", request] : []),
                    "--out", html]);
  timing.design = t1 - t0;
  timing.report = Date.now() - t1;
  const r = readJson(result);
  await checkPage(browser, html, expect(r, readJson(request), withRequest), r);
}

async function ilcCase(browser) {
  const out = path.join(work, "ilc_run.json"), html = path.join(work, "ilc_run.html");
  run("servotune-sim", ["ilc", "--local", "--plant-file", example("suspended_beam.json"),
                        "--trials", "20", "--structure", "full", "--out", out]);
  run("servotune", ["report", out, "--out", html]);
  const r = readJson(out);
  await checkPage(browser, html, expectIlcRun(r), r);
}

async function fleetCase(browser) {
  const dir = path.join(work, "fleet");
  fs.mkdirSync(path.join(dir, "m1"), { recursive: true });
  const request = example("peak_filter_request.json");
  run("servotune", ["design", "peak_filter", "--local", "--request", request,
                    "--out", path.join(dir, "m1", "result.json")]);
  fs.copyFileSync(request, path.join(dir, "m1", "request.json"));
  const result = readJson(path.join(dir, "m1", "result.json"));
  const index = {
    plugin: "peak_filter", selection: "kind=scan_stage", created: "2025-01-01T00:00:00Z",
    machines: [
      { machine_id: "stage-1", result: "m1/result.json", request: "m1/request.json",
        outcome: result.outcome || { feasible: true },
        status: { code: "OK" } },
      { machine_id: "stage-2", status: { code: "UNAVAILABLE", message: "no FRF measured" } },
    ],
  };
  fs.writeFileSync(path.join(dir, "index.json"), JSON.stringify(index));
  const out = path.join(work, "pages", "index.html");
  fs.mkdirSync(path.dirname(out));
  run("servotune", ["report", "--fleet", dir, "--out", out]);
  const { page, problems, fetched } = await openPage(browser, out);
  assert.strictEqual(await page.locator("table tbody tr").count(), 2, "one row per machine");
  const href = await page.getAttribute("table tbody tr a", "href");
  assert.strictEqual(href, "stage-1.html");
  assert.ok((await page.textContent("table")).includes("no FRF measured"));
  await page.click("table tbody tr a");
  await page.waitForFunction(() => window.servotuneReport && window.servotuneReport.ready,
                             null, { timeout: 60000 });
  const state = await page.evaluate(() => window.servotuneReport);
  assert.deepStrictEqual(state.errors, []);
  assert.ok(state.figures.some((f) => f.id.startsWith("nyquist-") && !f.missing),
            "the machine's page has its request-side figures");
  assert.deepStrictEqual(problems, []);
  assert.deepStrictEqual(fetched, []);
}

async function pngCase() {
  const request = example("analysis_request.json");
  const result = path.join(work, "analysis.json"), html = path.join(work, "analysis.html");
  const dir = path.join(work, "png");
  run("servotune", ["design", "analysis", "--local", "--request", request, "--out", result]);
  run("servotune", ["report", result, "--request", request, "--out", html, "--png", dir]);
  const expected = Object.keys(expectAnalysis(readJson(result), readJson(request)));
  const written = fs.readdirSync(dir).sort();
  assert.deepStrictEqual(written, expected.map((id) => id + ".png").sort(), "one PNG per figure");
  for (const file of written) assertNotBlank(fs.readFileSync(path.join(dir, file)), file);
}

const cases = {
  analysis: (b) => designCase(b, "analysis", expectAnalysis),
  peak_filter: (b) => designCase(b, "peak_filter", expectPeakFilter),
  peak_filter_without_request: (b) => designCase(b, "peak_filter", expectPeakFilter, false),
  resonant_filter: (b) => designCase(b, "resonant_filter", expectResonant),
  mode_shape: (b) => designCase(b, "mode_shape", expectModeShape),
  ilc_run: ilcCase,
  fleet: fleetCase,
};

(async () => {
  const started = Date.now();
  try {
    if (args.case === "png") {
      await pngCase();
    } else {
      if (!cases[args.case]) throw new Error("no case " + args.case);
      const t0 = Date.now();
      const browser = await chromium.launch({
        executablePath: process.env.SERVOTUNE_CHROMIUM || "/usr/bin/chromium",
        args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update",
               "--disable-sync"],
      });
      timing.launch = Date.now() - t0;
      try {
        await cases[args.case](browser);
      } finally {
        await browser.close();
      }
    }
    console.log("ok " + args.case + " (" + (Date.now() - started) + " ms; " +
                JSON.stringify(timing) + ")");
    fs.rmSync(work, { recursive: true, force: true });
  } catch (e) {
    console.error("FAILED " + args.case + ": " + (e.stack || e) + "\n(files kept in " + work + ")");
    process.exit(1);
  }
})();
