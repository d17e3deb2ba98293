// servotune report page: draws the figures of the report-data element with plotly.js.
//
// Every series is kept at full resolution (float64, decoded from base64). Series on an increasing
// x (frequency, time, trial) are decimated for drawing only: the visible x range is cut into one
// bucket per pixel column and each bucket keeps its first, lowest, highest and last point, so
// peaks survive and every drawn point is a data point (the hover read-out shows data). After each
// zoom or pan the visible range is decimated again from the full data, so zooming in reaches every
// point. window.servotuneReport exposes what was drawn (the browser tests read it).
(function () {
  "use strict";

  const state = { ready: false, errors: [], figures: [], timing: {}, redrawn: Promise.resolve() };
  const started = performance.now();
  window.servotuneReport = state;
  window.addEventListener("error", (e) => state.errors.push(String(e.message || e)));
  window.addEventListener("unhandledrejection", (e) => state.errors.push(String(e.reason)));

  const data = JSON.parse(document.getElementById("report-data").textContent);
  const decoded = [];

  // Array i as a Float64Array (base64 of little-endian float64), decoded once.
  function array(i) {
    if (i < 0) return null;
    if (!decoded[i]) {
      const text = atob(data.arrays[i]);
      const bytes = new Uint8Array(text.length);
      for (let k = 0; k < text.length; ++k) bytes[k] = text.charCodeAt(k);
      decoded[i] = new Float64Array(bytes.buffer);
    }
    return decoded[i];
  }

  function lowerBound(x, v) {
    let lo = 0, hi = x.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (x[mid] < v) lo = mid + 1; else hi = mid;
    }
    return lo;
  }

  // Indices of the points to draw of an increasing x in [x0, x1] (one neighbour beyond each
  // side so lines reach the edges): all of them, or per pixel-column bucket its lowest and highest
  // point in index order (min-max decimation: every extreme is drawn, so peaks stay).
  function decimate(x, y, x0, x1, buckets, log) {
    const i0 = Math.max(0, lowerBound(x, x0) - 1);
    const i1 = Math.min(x.length, lowerBound(x, x1) + 1);
    const n = i1 - i0;
    if (n <= 2 * buckets) {
      const all = new Int32Array(n);
      for (let k = 0; k < n; ++k) all[k] = i0 + k;
      return all;
    }
    const pos = log ? (v) => Math.log10(v) : (v) => v;
    const p0 = pos(x[i0]), p1 = pos(x[i1 - 1]);
    const scale = buckets / (p1 - p0 || 1);
    const keep = new Int32Array(2 * buckets + 4);
    let count = 0, bucket = -1, lo = -1, hi = -1;
    const flush = () => {
      if (lo < 0) return;
      if (lo === hi) keep[count++] = lo;
      else if (lo < hi) { keep[count++] = lo; keep[count++] = hi; }
      else { keep[count++] = hi; keep[count++] = lo; }
    };
    keep[count++] = i0;
    for (let k = i0 + 1; k < i1 - 1; ++k) {
      const b = Math.min(buckets - 1, Math.floor((pos(x[k]) - p0) * scale));
      if (b !== bucket) {
        flush();
        bucket = b;
        lo = hi = -1;
      }
      const v = y[k];
      if (v === v) {  // not NaN
        if (lo < 0 || v < y[lo]) lo = k;
        if (hi < 0 || v > y[hi]) hi = k;
      }
    }
    flush();
    keep[count++] = i1 - 1;
    return keep.subarray(0, count);
  }

  function gather(values, indices) {
    const out = new Float64Array(indices.length);
    for (let k = 0; k < indices.length; ++k) out[k] = values[indices[k]];
    return out;
  }

  const kPointBudget = 8000;
  // "#draw-all-points": no decimation (the reference tests/bench/report_bench.js measures).
  const drawAll = window.location.hash === "#draw-all-points";

  const palette = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                   "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"];

  function axisName(kind, row) { return row === 0 ? kind : kind + (row + 1); }

  function layoutOf(fig) {
    const rows = fig.y.length;
    const gap = 0.08, height = (1 - gap * (rows - 1)) / rows;
    const layout = {
      margin: { l: 70, r: 20, t: 10, b: 50 },
      hovermode: fig.sorted_x ? "x" : "closest",
      showlegend: true,
      legend: { orientation: "h", y: -0.2 - 0.04 * rows, yanchor: "top" },
      // Room for the legend below the plot: about three entries a row.
      height: 320 + 170 * (rows - 1) + 40 +
        18 * Math.max(0, Math.ceil(fig.series.filter((s) => s.legend).length / 3) - 2),
      xaxis: { title: { text: fig.x.label }, type: fig.x.log ? "log" : "linear",
               anchor: axisName("y", rows - 1), exponentformat: "power", showline: true,
               zeroline: false },
      shapes: [], annotations: [],
    };
    if (fig.x.range) {
      layout.xaxis.range = fig.x.log ? fig.x.range.map(Math.log10) : fig.x.range;
    }
    fig.y.forEach((axis, row) => {
      const top = 1 - row * (height + gap);
      const key = row === 0 ? "yaxis" : "yaxis" + (row + 1);
      layout[key] = { title: { text: axis.label }, type: axis.log ? "log" : "linear",
                      domain: [top - height, top], exponentformat: "power", showline: true,
                      zeroline: false };
      if (row > 0) layout[key].matches = undefined;
      if (axis.range) layout[key].range = axis.log ? axis.range.map(Math.log10) : axis.range;
    });
    if (fig.equal_aspect) {
      layout.yaxis.scaleanchor = "x";
      layout.yaxis.scaleratio = 1;
    }
    for (const line of fig.lines) {
      const yref = axisName("y", line.row);
      if (line.vertical) {
        layout.shapes.push({ type: "line", xref: "x", yref: yref + " domain", x0: line.at,
                             x1: line.at, y0: 0, y1: 1,
                             line: { color: line.color, width: 1, dash: "dot" } });
        if (line.label) {
          layout.annotations.push({ x: fig.x.log ? Math.log10(line.at) : line.at, xref: "x",
                                    y: 1, yref: yref + " domain", text: line.label,
                                    showarrow: false, font: { size: 10, color: line.color },
                                    yanchor: "bottom" });
        }
      } else {
        layout.shapes.push({ type: "line", xref: "x domain", yref: yref, x0: 0, x1: 1,
                             y0: line.at, y1: line.at,
                             line: { color: line.color, width: 1.2, dash: "dash" } });
        if (line.label) {
          const log = fig.y[line.row].log;
          layout.annotations.push({ x: 1, xref: "x domain", y: log ? Math.log10(line.at) : line.at,
                                    yref: yref, text: line.label, showarrow: false,
                                    xanchor: "right", yanchor: "bottom",
                                    font: { size: 10, color: line.color } });
        }
      }
    }
    return layout;
  }

  // Colours: a series' own, else one per legend group (a Bode pair shares it), in order.
  function colours(fig) {
    const byGroup = new Map();
    return fig.series.map((s) => {
      if (s.color) return s.color;
      const key = s.group || s.name;
      if (!byGroup.has(key)) byGroup.set(key, palette[byGroup.size % palette.length]);
      return byGroup.get(key);
    });
  }

  // The plotted trace of series s for the given visible x range (null: all).
  function traceOf(fig, s, color, range, buckets) {
    const x = array(s.x), y = array(s.y), hover = array(s.hover);
    let xs = x, ys = y, hs = hover;
    if (fig.sorted_x && !drawAll && x.length > 2 * buckets) {
      const lo = range ? range[0] : x[0], hi = range ? range[1] : x[x.length - 1];
      const keep = decimate(x, y, lo, hi, buckets, fig.x.log);
      xs = gather(x, keep);
      ys = gather(y, keep);
      hs = hover ? gather(hover, keep) : null;
    }
    const trace = {
      type: "scatter", name: s.name, x: xs, y: ys,
      mode: s.lines ? (s.markers ? "lines+markers" : "lines") : "markers",
      line: { color: color, width: s.width, dash: s.dash },
      marker: { color: color, size: 6 },
      opacity: s.opacity,
      xaxis: "x", yaxis: axisName("y", s.row),
      visible: s.visible ? true : "legendonly",
      showlegend: s.legend,
      hovertemplate: "%{x:.5g}, %{y:.5g}" + (hs ? "<br>" + s.hover_label + " %{customdata:.5g}" : "")
        + "<extra>" + s.name + "</extra>",
      connectgaps: false,
    };
    if (hs) trace.customdata = hs;
    if (s.labels.length && s.labels.length === xs.length) {
      trace.text = s.labels;
      trace.hovertemplate = "%{text}: " + trace.hovertemplate;
    }
    if (s.group) { trace.legendgroup = s.group; }
    return trace;
  }

  function visibleRange(gd, fig) {
    const ax = gd.layout.xaxis;
    if (!ax || ax.autorange === true || !ax.range) return null;
    const r = ax.range.map(Number);
    return fig.x.log ? [Math.pow(10, r[0]), Math.pow(10, r[1])] : r;
  }

  function toggleLog(gd, key) {
    const ax = gd.layout[key];
    Plotly.relayout(gd, { [key + ".type"]: ax.type === "log" ? "linear" : "log",
                          [key + ".autorange"]: true });
  }

  function draw(fig, element, entry) {
    const plot = element.querySelector(".plot");
    // One bucket per pixel column, fewer when many series share the plot: a figure draws at most
    // about kPointBudget points at a time (two per bucket), which keeps panning at display rate.
    const long = fig.series.filter((s) => array(s.x).length > 400).length || 1;
    const buckets = Math.max(100, Math.min(Math.round(plot.clientWidth || 1000),
                                           Math.floor(kPointBudget / (2 * long))));
    const colour = colours(fig);
    const traces = fig.series.map((s, i) => traceOf(fig, s, colour[i], null, buckets));
    const config = {
      responsive: true, displaylogo: false, showLink: false, scrollZoom: true,
      toImageButtonOptions: { format: "png", filename: fig.id },
      modeBarButtonsToAdd: [
        { name: "log / linear x axis", icon: Plotly.Icons.autoscale,
          click: (gd) => toggleLog(gd, "xaxis") },
        { name: "log / linear y axis", icon: Plotly.Icons.autoscale,
          click: (gd) => toggleLog(gd, "yaxis") },
      ],
    };
    const layout = layoutOf(fig);
    return Plotly.newPlot(plot, traces, layout, config).then((gd) => {
      const note = element.querySelector(".drawing");
      const update = () => {
        entry.series.forEach((e, i) => { e.drawn = gd.data[i].x.length; });
        const decimated = entry.series.filter((e) => e.drawn < e.points);
        if (decimated.length) {
          const full = Math.max(...decimated.map((e) => e.points));
          const drawn = Math.max(...decimated.map((e) => e.drawn));
          note.hidden = false;
          note.textContent = "Decimated for drawing only: at most " + drawn + " of " + full +
            " points per series are drawn at this zoom (each column of " + buckets +
            " across the plot keeps its lowest and highest point, so peaks stay); every drawn " +
            "point and hover read-out is a data point, the tables use all points, and zooming " +
            "in redraws from the full data.";
        } else {
          note.hidden = true;
        }
      };
      update();
      if (fig.sorted_x) {
        gd.on("plotly_relayout", () => {
          const range = visibleRange(gd, fig);
          const xs = [], ys = [], cs = [];
          fig.series.forEach((s, i) => {
            const t = traceOf(fig, s, colour[i], range, buckets);
            xs.push(t.x);
            ys.push(t.y);
            cs.push(t.customdata || null);
          });
          state.redrawn = Plotly.restyle(gd, { x: xs, y: ys, customdata: cs }).then(update);
        });
      }
      return gd;
    });
  }

  function start() {
    state.timing.parsed_ms = performance.now() - started;
    const pending = [];
    for (const fig of data.figures) {
      const entry = { id: fig.id, title: fig.title, missing: fig.missing, drawn: false,
                      series: fig.series.map((s) => ({ name: s.name, points: array(s.x).length,
                                                       drawn: 0 })) };
      state.figures.push(entry);
      if (fig.missing) continue;
      pending.push([fig, entry]);
    }
    // One figure per frame, so a large page stays responsive while it draws.
    const next = () => {
      if (!pending.length) {
        state.timing.drawn_ms = performance.now() - started;
        state.ready = true;
        document.body.setAttribute("data-ready", "true");
        return;
      }
      const [fig, entry] = pending.shift();
      const element = document.getElementById("fig-" + fig.id);
      draw(fig, element, entry).then(() => {
        entry.drawn = true;
        requestAnimationFrame(next);
      }, (e) => {
        state.errors.push("figure " + fig.id + ": " + e);
        requestAnimationFrame(next);
      });
    };
    next();
  }

  // PNG export (servotune report --png): each drawn figure as a PNG data URL.
  state.toPng = (id, width, height) => {
    const element = document.getElementById("fig-" + id);
    return Plotly.toImage(element.querySelector(".plot"),
                          { format: "png", width: width || 1000, height: height || 520 });
  };

  start();
})();
