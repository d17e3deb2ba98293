// Benchmark of a large report page (issue 17): the full dual-stage HDD resonant-filter result
// (9 plant cases x 25 101 points) opened in headless Chromium, measured as drawn (decimated for
// drawing) against the same page drawn with every point (#draw-all-points), in the same run:
// time until every figure is drawn, frame times while dragging a plot (pan), and the redraw after
// the drag. Run by hand (a design of ~10 s and a 17 MB page):
//
//   NODE_PATH=build/clients/report/assets/node_modules node tests/bench/report_bench.js \
//     --bin build/bin --data ../shared/data/hdd_benchmark [--work /tmp]
"use strict";

const { spawnSync } = require("child_process");
const fs = require("fs");
const path = require("path");
const { chromium } = require("playwright-core");

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].slice(2)] = process.argv[i + 1];
const work = fs.mkdtempSync(path.join(args.work || "/tmp", "report-bench-"));

function run(program, argv) {
  const t = Date.now();
  const r = spawnSync(path.join(args.bin, program), argv, { encoding: "utf8" });
  if (r.status !== 0 && r.status !== 3) throw new Error(program + ": " + r.stderr);
  return Date.now() - t;
}

const quantile = (v, q) => v.slice().sort((a, b) => a - b)[Math.floor(q * (v.length - 1))];

async function measure(browser, url, figure) {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  const t0 = Date.now();
  await page.goto(url);
  await page.waitForFunction(() => window.servotuneReport && window.servotuneReport.ready,
                             null, { timeout: 300000 });
  const ready = Date.now() - t0;
  const plot = "#fig-" + figure + " .plot";
  const drawn = await page.evaluate((sel) => {
    const gd = document.querySelector(sel);
    return Plotly.relayout(gd, { dragmode: "pan" }).then(
      () => gd.data.reduce((n, t) => n + t.x.length, 0));
  }, plot);
  const drag = page.locator("#fig-" + figure + " .nsewdrag").first();
  await drag.scrollIntoViewIfNeeded();
  const box = await drag.boundingBox();
  await page.evaluate(() => {
    window.frames_ = [];
    let last = performance.now();
    const tick = (t) => { window.frames_.push(t - last); last = t; requestAnimationFrame(tick); };
    requestAnimationFrame(tick);
  });
  const x0 = box.x + box.width * 0.7, y0 = box.y + box.height / 2;
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  const t1 = Date.now();
  for (let i = 1; i <= 40; ++i) await page.mouse.move(x0 - i * 8, y0);
  const dragMs = Date.now() - t1;
  const frames = (await page.evaluate(() => window.frames_)).slice(1);
  const t2 = Date.now();
  await page.mouse.up();
  await page.evaluate(() => window.servotuneReport.redrawn);
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const redraw = Date.now() - t2;
  await page.close();
  return { ready, drawn, dragMs, frameMedian: quantile(frames, 0.5), frameP95: quantile(frames, 0.95),
           redraw };
}

(async () => {
  const request = path.join(work, "hdd_request.json"), result = path.join(work, "hdd_result.json");
  const html = path.join(work, "hdd.html");
  console.log("make_hdd_request", run("make_hdd_request", ["--data", args.data, "--out", request]), "ms");
  console.log("design", run("servotune", ["design", "resonant_filter", "--local", "--request", request,
                                          "--out", result]), "ms");
  console.log("report", run("servotune", ["report", result, "--request", request, "--out", html]),
              "ms,", (fs.statSync(html).size / 1e6).toFixed(1), "MB");
  const browser = await chromium.launch({
    executablePath: process.env.SERVOTUNE_CHROMIUM || "/usr/bin/chromium",
    args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  });
  for (const figure of ["error", "modulus"]) {
    const decimated = await measure(browser, "file://" + html, figure);
    const full = await measure(browser, "file://" + html + "#draw-all-points", figure);
    console.log(figure, JSON.stringify({ decimated, full }));
    console.log(figure, "ratios (all points / decimated): ready",
                (full.ready / decimated.ready).toFixed(2), "drag",
                (full.dragMs / decimated.dragMs).toFixed(2), "median frame",
                (full.frameMedian / decimated.frameMedian).toFixed(2), "redraw",
                (full.redraw / decimated.redraw).toFixed(2));
  }
  await browser.close();
  fs.rmSync(work, { recursive: true, force: true });
})();
