/* gaitatlas atlas report: the page logic (no network; data from #atlas-data).
 *
 * Views: the rotatable 3-D diagram of the section states, speed–energy and a
 * 2-D view of any two keys (plotly). A branch is drawn as runs of points of
 * one gait class and one stability (thick solid = stable, thin dashed =
 * unstable), all runs of one (class, stability, pattern) in one plotly trace
 * per view with null between them and each point's [branch, index] in
 * customdata; bifurcations are markers by kind. Clicking selects a point:
 * panel (metrics, multipliers, footfalls + GRF, animation) and the URL
 * fragment #branch=ID&point=IDX. For a model with girdles, Hildebrand's gait
 * graph (D.gaitGraph: symmetric and asymmetric panels) is one more view:
 * hover names the gait, a click selects it like a branch point. The animation
 * dashes the far-side legs (D.farSide). window.gaitatlasReport exposes the
 * state for tests and scripting.
 */
(function () {
  "use strict";

  var D = JSON.parse(document.getElementById("atlas-data").textContent);
  var BR = new Map();
  D.branches.forEach(function (b) { BR.set(b.id, b); });
  var CLASS_NAMES = D.classes.map(function (c) { return c.name; });
  var CLASS_COLOR = {};
  D.classes.forEach(function (c) { CLASS_COLOR[c.name] = c.color; });

  // the generic keys; a model's own section keys are labelled by its
  // declaration (D.keyLabels, from Model.key_labels)
  var LABELS = {
    xd: "ẋ", yd: "ẏ", energy: "energy E [M g l0]",
    speed: "speed [√(g l0)]", stride_time: "stride time T [√(l0/g)]",
    stride_length: "stride length [l0]", max_compression: "max. leg compression [l0]",
    y: "y"
  };
  var PLAIN = { xd: "ẋ", yd: "ẏ" };
  Object.keys(D.keyLabels || {}).forEach(function (k) {
    LABELS[k] = D.keyLabels[k].label;
    PLAIN[k] = D.keyLabels[k].plain;
  });

  var st = {
    classOn: new Set(CLASS_NAMES),
    patternOn: new Set(D.patterns),
    labels3d: false,
    // bifurcation labels in 2-D: on, unless there are so many that they hide
    // the branches (the full-range biped atlas has 632; hover names each)
    labels2d: D.bifurcations.length <= 150,
    sel: null,          // {bid, idx, bif}
    keys2d: null,
    anim: { key: null, frame: 0, total: 0, playing: true, timer: null, data: null }
  };

  // ---- small helpers --------------------------------------------------------
  function $(id) { return document.getElementById(id); }
  function fmt(v, nd) {
    if (v === null || v === undefined || !isFinite(v)) return "–";
    nd = nd === undefined ? 4 : nd;
    var a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(nd - 1);
    return v.toFixed(nd);
  }
  function labelsOn(three) { return three ? st.labels3d : st.labels2d; }
  function ordinal(n) {
    var s = ["th", "st", "nd", "rd"], v = n % 100;
    return n + (s[(v - 20) % 10] || s[v] || s[0]);
  }
  function label(k) { return LABELS[k] || k; }
  function plain(k) { return PLAIN[k] || k; }
  function value(b, i, key) {
    if (b.cols[key] !== undefined) return b.cols[key][i];
    if (key === "max_compression") return b.comp[i];
    return null;
  }
  function allKeys() {
    var out = D.stateKeys.slice();
    D.pointKeys.forEach(function (k) { if (out.indexOf(k) < 0) out.push(k); });
    return out;
  }
  function className(b, i) { return CLASS_NAMES[b.cls[i]]; }
  function lighten(hex, amount) {
    var n = parseInt(hex.slice(1), 16);
    var r = (n >> 16) & 255, g = (n >> 8) & 255, bl = n & 255;
    r = Math.round(r + (255 - r) * amount); g = Math.round(g + (255 - g) * amount);
    bl = Math.round(bl + (255 - bl) * amount);
    return "rgb(" + r + "," + g + "," + bl + ")";
  }

  // ---- the bifurcation position in any key ---------------------------------
  function bifValue(f, key) {
    if (f.state[key] !== undefined) return f.state[key];
    if ((key === "energy" || key === "speed") && f[key] !== null && f[key] !== undefined) return f[key];
    var b = BR.get(f.branch);
    if (!b || b.n === 0) return null;
    var i = Math.max(0, Math.min(b.n - 1, Math.floor(f.idx)));
    var j = Math.min(i + 1, b.n - 1);
    var w = Math.max(0, Math.min(1, f.idx - i));
    var a = value(b, i, key), c = value(b, j, key);
    if (a === null || c === null) return null;
    return (1 - w) * a + w * c;
  }

  // ---- traces of one view -----------------------------------------------------
  function runsOf(b) {
    var out = [], s = 0;
    for (var i = 1; i <= b.n; i++) {
      if (i === b.n || b.cls[i] !== b.cls[s] || b.stable[i] !== b.stable[s]) {
        out.push([s, Math.min(i, b.n - 1)]);
        s = i;
      }
    }
    return out;
  }

  function hoverText(b, i) {
    return "<b>" + b.name + "</b><br>branch " + b.id + " · point " + i + "<br>" +
      className(b, i) + " · " + (b.stable[i] ? "stable" : "unstable") +
      "<br>speed " + fmt(b.cols.speed[i], 3) + " · E " + fmt(b.cols.energy[i], 3);
  }

  // one trace per (gait class, stability, pattern) and view: the runs of all
  // branches in it, each run followed by a null separator (plotly breaks the
  // line there), the point's [branch id, index] in customdata. One trace per
  // run made an atlas of 10^4 branches load in minutes (docs/reliability.md).
  function buildTraces(keys) {
    var three = keys.length === 3;
    var type = three ? "scatter3d" : "scatter";
    var traces = [], byGroup = {};
    D.branches.forEach(function (b) {
      if (!keys.every(function (k) { return value(b, 0, k) !== null && value(b, 0, k) !== undefined; })) return;
      runsOf(b).forEach(function (r) {
        var cls = className(b, r[0]), stable = !!b.stable[r[0]];
        var g = cls + "|" + (stable ? 1 : 0) + "|" + b.pattern;
        var t = byGroup[g];
        if (!t) {
          t = byGroup[g] = { type: type, mode: "lines+markers", x: [], y: [], customdata: [], text: [],
            hovertemplate: "%{text}<extra></extra>", showlegend: false, connectgaps: false,
            line: { color: CLASS_COLOR[cls], width: stable ? (three ? 7 : 3.6) : (three ? 2.5 : 1.3),
              dash: stable ? "solid" : "dash" },
            marker: { size: three ? 1.8 : 3, color: CLASS_COLOR[cls] },
            meta: { kind: "branch", cls: cls, pattern: b.pattern, stable: stable, branches: [] } };
          if (three) t.z = [];
          traces.push(t);
        }
        if (t.x.length) {           // the break between two runs
          t.x.push(null); t.y.push(null); if (three) t.z.push(null);
          t.customdata.push(null); t.text.push("");
        }
        var m = t.meta.branches;
        if (m[m.length - 1] !== b.id) m.push(b.id);
        for (var i = r[0]; i <= r[1]; i++) {
          t.x.push(value(b, i, keys[0])); t.y.push(value(b, i, keys[1]));
          if (three) t.z.push(value(b, i, keys[2]));
          t.customdata.push([b.id, i]);
          t.text.push(hoverText(b, i));
        }
      });
    });
    // bifurcations: one trace per (kind, pattern)
    var groups = {};
    D.bifurcations.forEach(function (f) {
      var pos = keys.map(function (k) { return bifValue(f, k); });
      if (pos.some(function (v) { return v === null || v === undefined || !isFinite(v); })) return;
      var g = f.kind + "|" + f.pattern;
      if (!groups[g]) {
        var sty = D.bifStyles[f.kind] || { symbol2d: "diamond-open", symbol3d: "diamond-open", short: "?", name: f.kind };
        groups[g] = { type: type, mode: labelsOn(three) ? "markers+text" : "markers", x: [], y: [],
          customdata: [], text: [], hovertext: [], hovertemplate: "%{hovertext}<extra></extra>",
          textposition: "top right", textfont: { size: 9, color: "#444" }, showlegend: false,
          marker: { symbol: three ? sty.symbol3d : sty.symbol2d, size: three ? 5 : 8, color: "#111",
            line: { color: "#111", width: 1.4 } },
          meta: { kind: "bifurcation", bifKind: f.kind, pattern: f.pattern } };
        if (three) groups[g].z = [];
      }
      var t = groups[g];
      t.x.push(pos[0]); t.y.push(pos[1]); if (three) t.z.push(pos[2]);
      t.customdata.push([f.branch, f.point, f.id]);
      t.text.push(f.short + f.id);
      t.hovertext.push("<b>" + f.short + f.id + "</b> " + f.name + "<br>" + f.pattern +
        "<br>branches " + f.branches.join(", ") + "<br>E " + fmt(f.energy, 4) + " · speed " + fmt(f.speed, 4));
    });
    Object.keys(groups).forEach(function (g) { traces.push(groups[g]); });
    // the selected point
    var s = { type: type, mode: "markers", x: [], y: [], hoverinfo: "skip", showlegend: false,
      marker: { size: three ? 9 : 13, color: "rgba(255,200,0,0.85)", line: { color: "#000", width: 2 } },
      meta: { kind: "selected" } };
    if (three) s.z = [];
    traces.push(s);
    return traces;
  }

  function axis(k) {
    return { title: { text: label(k) }, zeroline: false, gridcolor: "#eee" };
  }

  function layoutFor(keys) {
    if (keys.length === 3) {
      return { margin: { l: 0, r: 0, t: 10, b: 0 }, uirevision: "3d", hovermode: "closest",
        scene: { xaxis: axis(keys[0]), yaxis: axis(keys[1]), zaxis: axis(keys[2]),
          aspectmode: "cube", camera: { eye: { x: -1.45, y: -1.3, z: 0.8 } } } };
    }
    return { margin: { l: 56, r: 12, t: 8, b: 44 }, uirevision: keys.join("-"), hovermode: "closest",
      xaxis: axis(keys[0]), yaxis: axis(keys[1]), dragmode: "zoom", plot_bgcolor: "#fff" };
  }

  var PLOTS = [];   // {div, keys}

  function visibility(traces) {
    return traces.map(function (t) {
      var m = t.meta || {};
      if (m.kind === "branch") return st.classOn.has(m.cls) && st.patternOn.has(m.pattern);
      if (m.kind === "bifurcation") return st.patternOn.has(m.pattern);
      return true;
    });
  }

  function draw(plot) {
    var traces = buildTraces(plot.keys);
    var vis = visibility(traces);
    traces.forEach(function (t, i) { t.visible = vis[i]; });
    setSelectedIn(traces, plot.keys);
    var config = { displaylogo: false, responsive: true, scrollZoom: plot.keys.length === 3,
      modeBarButtonsToRemove: ["sendDataToCloud"] };
    return Plotly.react(plot.div, traces, layoutFor(plot.keys), config).then(function () {
      if (!plot.bound) {
        plot.div.on("plotly_click", function (ev) {
          if (!ev || !ev.points || !ev.points.length) return;
          var cd = bifurcationAt(plot, ev) || ev.points[0].customdata;
          if (!cd) return;
          select(cd[0], cd[1], cd.length > 2 ? cd[2] : null, true);
        });
        plot.bound = true;
      }
    });
  }

  // a click within a few pixels of a bifurcation marker (2-D views) selects the
  // bifurcation even where a branch's own point lies closer
  function bifurcationAt(plot, ev) {
    if (plot.keys.length === 3 || !ev.event || !plot.div._fullLayout) return null;
    var gd = plot.div, fl = gd._fullLayout, box = gd.getBoundingClientRect();
    var best = null, bd = 7;
    gd.data.forEach(function (t) {
      if (!t.meta || t.meta.kind !== "bifurcation" || t.visible === false) return;
      for (var k = 0; k < t.x.length; k++) {
        var px = box.left + fl._size.l + fl.xaxis.l2p(t.x[k]);
        var py = box.top + fl._size.t + fl.yaxis.l2p(t.y[k]);
        var d = Math.hypot(px - ev.event.clientX, py - ev.event.clientY);
        if (d < bd) { bd = d; best = t.customdata[k]; }
      }
    });
    return best;
  }

  function setSelectedIn(traces, keys) {
    var s = traces[traces.length - 1];
    s.x = []; s.y = []; if (keys.length === 3) s.z = [];
    if (!st.sel) return;
    var b = BR.get(st.sel.bid);
    var v = keys.map(function (k) { return value(b, st.sel.idx, k); });
    if (v.some(function (x) { return x === null || x === undefined; })) return;
    s.x = [v[0]]; s.y = [v[1]]; if (keys.length === 3) s.z = [v[2]];
  }

  function refreshSelected() {
    PLOTS.forEach(function (plot) {
      var data = plot.div.data;
      if (!data) return;
      var n = data.length - 1;
      var upd = { x: [[]], y: [[]] };
      if (plot.keys.length === 3) upd.z = [[]];
      if (st.sel) {
        var b = BR.get(st.sel.bid);
        var v = plot.keys.map(function (k) { return value(b, st.sel.idx, k); });
        if (!v.some(function (x) { return x === null || x === undefined; })) {
          upd.x = [[v[0]]]; upd.y = [[v[1]]]; if (plot.keys.length === 3) upd.z = [[v[2]]];
        }
      }
      Plotly.restyle(plot.div, upd, [n]);
    });
    refreshGaitGraph();
  }

  function refreshVisibility() {
    PLOTS.forEach(function (plot) {
      if (!plot.div.data) return;
      var vis = visibility(plot.div.data);
      var mode = plot.div.data.map(function (t) {
        if (t.meta && t.meta.kind === "bifurcation") return labelsOn(plot.keys.length === 3) ? "markers+text" : "markers";
        return t.mode;
      });
      Plotly.restyle(plot.div, { visible: vis, mode: mode });
    });
    refreshGaitGraph();
  }

  // ---- Hildebrand's gait graph (models with girdles: D.gaitGraph) -------------------
  // rows [branch, point, hind duty factor, fore lag, symmetric, class index, region, leads]
  var GG = [];        // {div, sym}
  var GGI = {};       // "bid:idx" -> row
  (D.gaitGraph || []).forEach(function (g) { GGI[g[0] + ":" + g[1]] = g; });

  function ggHover(g) {
    var b = BR.get(g[0]);
    return "<b>" + CLASS_NAMES[g[5]] + "</b><br>" + g[6] + (g[7] ? ", " + g[7] : "") +
      (g[4] ? " (symmetric)" : " (asymmetric)") +
      "<br>hind duty factor " + fmt(g[2], 3) + " · fore lag " + fmt(g[3], 3) +
      "<br>" + b.name + "<br>branch " + g[0] + " · point " + g[1];
  }

  function ggSymbol(g) {
    if (g[4]) return "circle";
    return g[7] === "rotary" ? "triangle-up" : (g[7] === "transverse" ? "circle" : "square");
  }

  function ggTraces(sym) {
    var groups = {}, order = [];
    (D.gaitGraph || []).forEach(function (g) {
      if (!!g[4] !== sym) return;
      var b = BR.get(g[0]), cls = CLASS_NAMES[g[5]], key = cls + "|" + b.pattern;
      if (!groups[key]) {
        groups[key] = { type: "scatter", mode: "markers", x: [], y: [], customdata: [], text: [],
          hovertemplate: "%{text}<extra></extra>", showlegend: false,
          marker: { size: 8, color: CLASS_COLOR[cls], symbol: [], line: { color: "#000", width: 0.6 } },
          meta: { kind: "branch", cls: cls, pattern: b.pattern } };
        order.push(key);
      }
      var t = groups[key];
      t.x.push(g[2]); t.y.push(g[3]); t.customdata.push([g[0], g[1]]); t.text.push(ggHover(g));
      t.marker.symbol.push(ggSymbol(g));
    });
    var traces = order.map(function (k) { return groups[k]; });
    var s = { type: "scatter", mode: "markers", x: [], y: [], hoverinfo: "skip", showlegend: false,
      marker: { size: 15, color: "rgba(255,200,0,0.85)", line: { color: "#000", width: 2 } },
      meta: { kind: "selected" } };
    var g = st.sel ? GGI[st.sel.bid + ":" + st.sel.idx] : null;
    if (g && !!g[4] === sym) { s.x = [g[2]]; s.y = [g[3]]; }
    traces.push(s);
    return traces;
  }

  function ggLayout(sym) {
    var shapes = [{ type: "line", xref: "x", yref: "paper", x0: 0.5, x1: 0.5, y0: 0, y1: 1,
      line: { color: "#555", width: 1.2 } }];
    var notes = [
      { text: "runs", x: 0.25, y: 1.0, xref: "x", yref: "paper", yanchor: "bottom", showarrow: false, font: { size: 11, color: "#444" } },
      { text: "walks", x: 0.75, y: 1.0, xref: "x", yref: "paper", yanchor: "bottom", showarrow: false, font: { size: 11, color: "#444" } }];
    if (sym) {
      shapes.push({ type: "rect", xref: "paper", yref: "y", x0: 0, x1: 1, y0: 0, y1: 0.5, fillcolor: "#dbe9f6",
        opacity: 0.5, line: { width: 0 }, layer: "below" });
      shapes.push({ type: "rect", xref: "paper", yref: "y", x0: 0, x1: 1, y0: 0.5, y1: 1, fillcolor: "#fbe3d6",
        opacity: 0.5, line: { width: 0 }, layer: "below" });
      [[0, "solid"], [0.5, "solid"], [1, "solid"], [0.25, "dash"], [0.75, "dash"]].forEach(function (l) {
        shapes.push({ type: "line", xref: "paper", yref: "y", x0: 0, x1: 1, y0: l[0], y1: l[0],
          line: { color: l[1] === "solid" ? "#555" : "#999", width: 1, dash: l[1] } });
      });
      [[0.125, "lateral sequence, lateral couplets"], [0.375, "lateral sequence, diagonal couplets"],
       [0.625, "diagonal sequence, diagonal couplets"], [0.875, "diagonal sequence, lateral couplets"],
       [0.02, "pace"], [0.52, "trot"], [0.27, "single-foot"], [0.77, "single-foot"]].forEach(function (a) {
        notes.push({ text: a[1], x: a[1].indexOf(",") > 0 ? 0.01 : 0.99, y: a[0], xref: "paper", yref: "y",
          xanchor: a[1].indexOf(",") > 0 ? "left" : "right", showarrow: false, font: { size: 9, color: "#555" } });
      });
    }
    return { margin: { l: 56, r: 12, t: 22, b: 44 }, hovermode: "closest", plot_bgcolor: "#fff",
      uirevision: sym ? "gg-sym" : "gg-asym", shapes: shapes, annotations: notes,
      xaxis: { title: { text: "hind duty factor" }, range: [0, 1], zeroline: false, gridcolor: "#eee" },
      yaxis: { title: { text: sym ? "fore lag (same side, of the stride)" : "lead fore lag behind lead hind" },
        range: [-0.03, 1.03], zeroline: false, gridcolor: "#eee" } };
  }

  function drawGaitGraph(plot) {
    var traces = ggTraces(plot.sym);
    var vis = visibility(traces);
    traces.forEach(function (t, i) { t.visible = vis[i]; });
    return Plotly.react(plot.div, traces, ggLayout(plot.sym),
      { displaylogo: false, responsive: true, modeBarButtonsToRemove: ["sendDataToCloud"] }).then(function () {
      if (!plot.bound) {
        plot.div.on("plotly_click", function (ev) {
          if (!ev || !ev.points || !ev.points.length) return;
          var cd = ev.points[0].customdata;
          if (cd) select(cd[0], cd[1], null, true);
        });
        plot.bound = true;
      }
    });
  }

  function refreshGaitGraph() {
    GG.forEach(function (plot) {
      var data = plot.div.data;
      if (!data) return;
      var g = st.sel ? GGI[st.sel.bid + ":" + st.sel.idx] : null;
      var on = g && !!g[4] === plot.sym;
      Plotly.restyle(plot.div, { x: [on ? [g[2]] : []], y: [on ? [g[3]] : []] }, [data.length - 1]);
      Plotly.restyle(plot.div, { visible: visibility(data) });
    });
  }

  // ---- filters -----------------------------------------------------------------
  function checkbox(parent, text, checked, color, onChange, dataAttr) {
    var lab = document.createElement("label");
    var inp = document.createElement("input");
    inp.type = "checkbox"; inp.checked = checked;
    Object.keys(dataAttr || {}).forEach(function (k) { inp.dataset[k] = dataAttr[k]; });
    inp.addEventListener("change", function () { onChange(inp.checked); });
    lab.appendChild(inp);
    if (color) {
      var sw = document.createElement("span");
      sw.className = "swatch"; sw.style.background = color;
      lab.appendChild(sw);
    }
    lab.appendChild(document.createTextNode(text));
    parent.appendChild(lab);
    return inp;
  }

  function buildFilters() {
    var counts = {};
    D.branches.forEach(function (b) { b.cls.forEach(function (c) { counts[c] = (counts[c] || 0) + 1; }); });
    D.classes.forEach(function (c, i) {
      checkbox($("f-classes"), c.name + " (" + (counts[i] || 0) + ")", true, c.color, function (on) {
        if (on) st.classOn.add(c.name); else st.classOn.delete(c.name);
        refreshVisibility();
      }, { cls: c.name });
    });
    D.patterns.forEach(function (p) {
      var n = D.branches.filter(function (b) { return b.pattern === p; }).length;
      checkbox($("f-patterns"), p + " (" + n + ")", true, null, function (on) {
        if (on) st.patternOn.add(p); else st.patternOn.delete(p);
        refreshVisibility();
      }, { pattern: p });
    });
    $("opt-labels3d").addEventListener("change", function () {
      st.labels3d = $("opt-labels3d").checked;
      refreshVisibility();
    });
    $("opt-labels2d").checked = st.labels2d;
    $("opt-labels2d").addEventListener("change", function () {
      st.labels2d = $("opt-labels2d").checked;
      refreshVisibility();
    });
    var sym = { "circle-open": "○", "square-open": "□", "triangle-up-open": "△", "x-thin-open": "×",
      "diamond-open": "◇", "triangle-down-open": "▽", "cross": "+" };
    $("bif-key").textContent = Object.keys(D.bifStyles).map(function (k) {
      var s = D.bifStyles[k];
      var two = sym[s.symbol2d] || "◇", three = sym[s.symbol3d] || "◇";
      return (two === three ? two : two + "/" + three) + " " + s.short + " " + s.name;
    }).join("   ");
  }

  function buildSelects() {
    var keys = allKeys();
    var x = keys.indexOf("xd") >= 0 ? "xd" : keys[0];
    var y = keys.indexOf("yd") >= 0 ? "yd" : keys[1];
    st.keys2d = [x, y];
    [["sel-x", 0], ["sel-y", 1]].forEach(function (sv) {
      var sel = $(sv[0]);
      keys.forEach(function (k) {
        var o = document.createElement("option");
        o.value = k; o.textContent = plain(k);
        if (k === st.keys2d[sv[1]]) o.selected = true;
        sel.appendChild(o);
      });
      sel.addEventListener("change", function () {
        st.keys2d[sv[1]] = sel.value;
        PLOTS[2].keys = st.keys2d.slice();
        draw(PLOTS[2]);
      });
    });
  }

  // ---- the panel -----------------------------------------------------------------
  function setCell(id, text, raw) {
    var el = $(id);
    el.textContent = text;
    if (raw !== undefined) el.dataset.value = String(raw);
  }

  function footIntervals(b, i) {
    // [[leg, a, b]] in t/T with wrapping stances split at the stride's start
    var out = [];
    b.foot[i].forEach(function (f) {
      var leg = f[0], td = f[1], lo = f[2];
      if (lo >= td) out.push([leg, td, lo]);
      else { out.push([leg, td, 1]); out.push([leg, 0, lo]); }
    });
    return out;
  }

  function dutyFactors(b, i) {
    var d = {};
    b.foot[i].forEach(function (f) {
      var len = f[2] >= f[1] ? f[2] - f[1] : 1 - f[1] + f[2];
      d[f[0]] = (d[f[0]] || 0) + len;
    });
    return d;
  }

  function multiplierList(b, i) {
    // a real multiplier is embedded as one number, a complex one as [re, im]
    var mu = b.mult[i].map(function (m) {
      if (typeof m === "number") m = [m, 0];
      return { re: m[0], im: m[1], abs: Math.hypot(m[0], m[1]) };
    });
    mu.sort(function (a, c) { return c.abs - a.abs; });
    var one = -1, best = Infinity;
    mu.forEach(function (m, k) {
      var d = Math.hypot(m.re - 1, m.im);
      if (d < best) { best = d; one = k; }
    });
    var ul = $("p-mult");
    ul.innerHTML = "";
    mu.forEach(function (m, k) {
      var li = document.createElement("li");
      var txt = Math.abs(m.im) > 1e-9 ? fmt(m.re, 4) + (m.im >= 0 ? " + " : " − ") + fmt(Math.abs(m.im), 4) + "i"
        : fmt(m.re, 4);
      txt += "   |μ| = " + fmt(m.abs, 4);
      if (k === one && best < 1e-4) { txt += " — trivial: the family direction (+1)"; li.className = "trivial"; }
      else if (m.abs < 1e-8) { txt += " — trivial zero"; li.className = "trivial"; }
      else if (m.abs > 1 + 1e-6) li.className = "unstable";
      li.textContent = txt;
      ul.appendChild(li);
    });
    $("mult-note").textContent = (b.pattern.indexOf("symmetric") === 0 ? "(half-stride map)" : "(full-stride map)");
  }

  // a leg's GRF as embedded (report.py grf_code): [first nonzero sample,
  // integers of 1/grfScale M g up to the last nonzero one]; [] = unloaded
  function grfValues(code) {
    var n = D.meta.grfSamples, out = [];
    for (var k = 0; k < n; k++) out.push(0);
    for (var j = 1; j < code.length; j++) out[code[0] + j - 1] = code[j] / D.meta.grfScale;
    return out;
  }

  function grfPlot(b, i) {
    var legs = D.legs;
    var grf = null;
    if (b.grf[i]) {
      grf = {};
      Object.keys(b.grf[i]).forEach(function (leg) { grf[leg] = grfValues(b.grf[i][leg]); });
    }
    var div = $("plot-grf");
    var shapes = [], traces = [];
    var rows = legs.length;
    footIntervals(b, i).forEach(function (iv) {
      var r = legs.indexOf(iv[0]);
      var y0 = rows - 1 - r;
      shapes.push({ type: "rect", xref: "x", yref: "y2", x0: iv[1], x1: iv[2], y0: y0 - 0.32, y1: y0 + 0.32,
        fillcolor: D.legColors[iv[0]] || "#555", line: { color: "#000", width: 0.6 } });
    });
    shapes.push({ type: "line", xref: "x", yref: "y", x0: 0, x1: 1, y0: 1, y1: 1,
      line: { color: "#999", width: 1, dash: "dot" } });
    if (grf) {
      var n = D.meta.grfSamples;
      var t = [];
      for (var k = 0; k < n; k++) t.push(k / (n - 1));
      var total = t.map(function () { return 0; });
      legs.forEach(function (leg) {
        if (!grf[leg]) return;
        grf[leg].forEach(function (v, k) { total[k] += v; });
      });
      if (legs.length > 1) traces.push({ x: t, y: total, mode: "lines", name: "total", line: { color: "#bbb", width: 3 }, hoverinfo: "skip" });
      legs.forEach(function (leg, r) {
        if (!grf[leg]) return;
        traces.push({ x: t, y: grf[leg], mode: "lines", name: "leg " + leg,
          line: { color: D.legColors[leg] || "#555", width: 2, dash: r === 0 ? "solid" : "dash" } });
      });
    }
    var layout = {
      margin: { l: 44, r: 8, t: 4, b: 36 }, showlegend: true,
      legend: { orientation: "h", x: 1, xanchor: "right", y: 0.66, yanchor: "top", font: { size: 10 } },
      xaxis: { range: [0, 1], title: { text: "normalised stride time t/T" }, zeroline: false },
      yaxis: { domain: [0, 0.68], title: { text: "vertical GRF [M g]" }, rangemode: "tozero", zeroline: false },
      yaxis2: { domain: [0.76, 1], range: [-0.6, rows - 0.4], tickvals: legs.map(function (l, r) { return rows - 1 - r; }),
        ticktext: legs, zeroline: false, showgrid: false, fixedrange: true },
      shapes: shapes,
      annotations: grf ? [] : [{ text: "this stride could not be regenerated", x: 0.5, y: 0.5, xref: "paper", yref: "paper", showarrow: false }]
    };
    // an invisible trace on yaxis2 so that axis exists
    traces.push({ x: [0], y: [0], yaxis: "y2", mode: "markers", marker: { opacity: 0 }, hoverinfo: "skip", showlegend: false });
    Plotly.react(div, traces, layout, { displaylogo: false, responsive: true, displayModeBar: false });
  }

  function renderPanel() {
    var sel = st.sel;
    $("panel-empty").hidden = true;
    $("panel-error").hidden = true;
    $("panel-body").hidden = false;
    var b = BR.get(sel.bid), i = sel.idx;
    $("p-title").textContent = b.name;
    $("p-sub").textContent = "branch " + b.id + " · " + b.pattern + " · point " + i + " of " + b.n +
      " (points 0–" + (b.n - 1) + ")";
    $("panel-body").dataset.branch = b.id;
    $("panel-body").dataset.point = i;
    // bifurcations at this point: the clicked one, and any within one point of it
    var near = D.bifurcations.filter(function (f) {
      return f.id === sel.bif || (f.branch === b.id && Math.abs(f.idx - i) < 1);
    });
    near.sort(function (f, g) { return (g.id === sel.bif) - (f.id === sel.bif) || f.idx - g.idx; });
    var bifText = near.map(function (f) {
      return "bifurcation " + f.short + f.id + " (" + f.name + ") at point " + fmt(f.idx, 2) +
        " of branch " + f.branch + (f.branches.length > 1 ? ", joining branches " + f.branches.join(", ") : "");
    }).join("; ");
    if (bifText) bifText += ".";
    $("p-bif").textContent = bifText;
    var cls = className(b, i);
    setCell("m-class", cls, cls);
    $("m-class").style.borderLeft = "10px solid " + CLASS_COLOR[cls];
    $("m-class").style.paddingLeft = "5px";
    setCell("m-stable", b.stable[i] ? "stable" : "unstable", b.stable[i] ? "stable" : "unstable");
    setCell("m-speed", fmt(b.cols.speed[i], 5) + " √(g l0)", b.cols.speed[i]);
    setCell("m-energy", fmt(b.cols.energy[i], 5) + " M g l0", b.cols.energy[i]);
    setCell("m-T", fmt(b.cols.stride_time[i], 5) + " √(l0/g)", b.cols.stride_time[i]);
    setCell("m-L", fmt(b.cols.stride_length[i], 5) + " l0", b.cols.stride_length[i]);
    var d = dutyFactors(b, i);
    setCell("m-duty", Object.keys(d).sort().map(function (l) { return l + " " + fmt(d[l], 3); }).join(", ") || "–");
    var gg = GGI[b.id + ":" + i];
    $("m-gg-row").hidden = !gg;
    setCell("m-gg", gg ? "hind duty factor " + fmt(gg[2], 3) + ", fore lag " + fmt(gg[3], 3) + " (" +
      (gg[4] ? "symmetric" : "asymmetric") + ", " + gg[6] + (gg[7] ? ", " + gg[7] : "") + ")" : "–",
      gg ? gg[3] : "");
    var h = b.humps[i] || {};
    setCell("m-humps", Object.keys(h).sort().map(function (l) { return l + " " + h[l]; }).join(", ") || "–");
    setCell("m-osc", String(b.osc[i]), b.osc[i]);
    setCell("m-comp", b.comp[i] === null ? "–" : fmt(b.comp[i], 4) + " l0", b.comp[i]);
    setCell("m-state", b.keys.map(function (k) { return plain(k) + " = " + fmt(b.cols[k][i], 5); }).join(",  "));
    multiplierList(b, i);
    grfPlot(b, i);
    startAnimation(b, i);
  }

  function showError(msg) {
    $("panel-empty").hidden = true;
    $("panel-body").hidden = true;
    $("panel-error").hidden = false;
    $("panel-error").textContent = msg;
  }

  // ---- selection and the URL fragment ------------------------------------------------
  function select(bid, idx, bif, updateHash) {
    bid = Number(bid); idx = Number(idx);
    var b = BR.get(bid);
    if (!b) { showError("There is no branch " + bid + " in this atlas."); return false; }
    if (!(idx >= 0 && idx < b.n && Math.floor(idx) === idx)) {
      showError("Branch " + bid + " has points 0–" + (b.n - 1) + "; there is no point " + idx + ".");
      return false;
    }
    var same = st.sel && st.sel.bid === bid && st.sel.idx === idx && st.sel.bif === (bif === undefined ? null : bif);
    st.sel = { bid: bid, idx: idx, bif: bif === undefined ? null : bif };
    if (updateHash) {
      var h = "#branch=" + bid + "&point=" + idx;
      if (location.hash !== h) { st.ignoreHash = h; location.hash = h; }
    }
    if (!same) { refreshSelected(); renderPanel(); }
    return true;
  }

  function parseHash() {
    var h = location.hash.replace(/^#/, "");
    if (!h) return null;
    var q = {};
    h.split("&").forEach(function (kv) {
      var p = kv.split("=");
      if (p.length === 2) q[decodeURIComponent(p[0])] = decodeURIComponent(p[1]);
    });
    if (q.branch === undefined || q.point === undefined) return null;
    return { bid: Number(q.branch), idx: Number(q.point) };
  }

  window.addEventListener("hashchange", function () {
    if (st.ignoreHash && location.hash === st.ignoreHash) { st.ignoreHash = null; return; }
    var s = parseHash();
    if (s) select(s.bid, s.idx, null, false);
  });

  // ---- animation ---------------------------------------------------------------------
  function springPath(j, f, rest, coils) {
    coils = coils || 6;
    var lead = 0.18, width = 0.09;
    var vx = f[0] - j[0], vy = f[1] - j[1];
    var len = Math.hypot(vx, vy);
    if (len < 1e-12) return [j, f];
    var ux = vx / len, uy = vy / len, nx = -uy, ny = ux;
    var leadLen = Math.min(lead * rest, 0.45 * len);
    var body = len - 2 * leadLen, body0 = rest * (1 - 2 * lead);
    var m = 2 * coils;
    var stroke0 = Math.hypot(body0 / m, 2 * width * rest);
    var half = 0.5 * Math.sqrt(Math.max(stroke0 * stroke0 - (body / m) * (body / m), 0));
    var pts = [j, [j[0] + leadLen * ux, j[1] + leadLen * uy]];
    for (var k = 0; k < m; k++) {
      var a = leadLen + (k + 0.5) * body / m, s = k % 2 === 0 ? half : -half;
      pts.push([j[0] + a * ux + s * nx, j[1] + a * uy + s * ny]);
    }
    pts.push([j[0] + (len - leadLen) * ux, j[1] + (len - leadLen) * uy]);
    pts.push(f);
    return pts;
  }

  // an animation as embedded (report.py track_code/anim_frames): each track
  // flat integers of 1/trackScale l0, the first frame's values, then each
  // frame's change; a leg without "j" has its joint at the trunk's first point
  function trackValues(code) {
    var n = D.meta.frames, k = code.length / n, s = D.meta.trackScale, out = [], acc = [];
    for (var c = 0; c < k; c++) acc.push(0);
    for (var f = 0; f < n; f++) {
      var row = [];
      for (var c2 = 0; c2 < k; c2++) { acc[c2] += code[f * k + c2]; row.push(acc[c2] / s); }
      out.push(row);
    }
    return out;
  }

  function animFrames(a) {
    var trunk = trackValues(a.trunk), legs = {}, seg = {};
    Object.keys(a.legs).forEach(function (leg) {
      var L = a.legs[leg];
      legs[leg] = { f: trackValues(L.f), s: L.s, r: L.r,
        j: L.j ? trackValues(L.j) : trunk.map(function (t) { return [t[0], t[1]]; }) };
    });
    Object.keys(a.seg || {}).forEach(function (name) { seg[name] = trackValues(a.seg[name]); });
    return { trunk: trunk, legs: legs, seg: seg, L: a.L, view: a.view };
  }

  function nearestAnimated(b, i) {
    if (!b.anim.length) return null;
    var best = b.anim[0];
    b.anim.forEach(function (j) { if (Math.abs(j - i) < Math.abs(best - i)) best = j; });
    return best;
  }

  function startAnimation(b, i) {
    var A = st.anim;
    var j = D.anims[b.id + ":" + i] ? i : nearestAnimated(b, i);
    var note = $("anim-note");
    if (j === null) {
      A.data = null; A.key = null;
      note.textContent = "No animation frames are stored for this branch.";
      drawFrame();
      return;
    }
    if (j === i) note.textContent = "Frames of this point (one stride, looped).";
    else note.textContent = "No frames are stored for point " + i + " (the report samples every " +
      ordinal(D.meta.every) + " point of a branch and the bifurcations); showing the nearest sampled point " + j + ".";
    note.dataset.shown = j;
    var key = b.id + ":" + j;
    if (A.key !== key) { A.key = key; A.data = animFrames(D.anims[key]); A.frame = 0; A.total = 0; }
    if (!A.timer) A.timer = setInterval(tick, 1000 / 25);
    drawFrame();
  }

  function tick() {
    var A = st.anim;
    if (!A.playing || !A.data) return;
    A.total += 1;
    drawFrame();
  }

  function drawFrame() {
    var A = st.anim;
    var cv = $("anim"), ctx = cv.getContext("2d");
    var W = cv.width, H = cv.height;
    ctx.clearRect(0, 0, W, H);
    var counter = $("anim-frame");
    if (!A.data) { counter.textContent = "no frames"; counter.dataset.frame = "0"; return; }
    var a = A.data, n = a.trunk.length;
    var k = A.total % n, loop = Math.floor(A.total / n);
    var dx = loop * a.L;
    var tr = a.trunk[k];
    var cx = 0, cnt = tr.length / 2;
    for (var q = 0; q < tr.length; q += 2) cx += tr[q];
    cx = cx / cnt + dx;
    // one scale for the whole stride (report.py anim_view): every frame's body and feet inside
    var v = a.view;
    var scale = Math.min(H / (v[1] - v[0]), W / 2 / v[2]);   // px per l0
    var y0 = H + v[0] * scale;        // ground line in px
    function X(x) { return W / 2 + (x - cx) * scale; }
    function Y(y) { return y0 - y * scale; }
    // ground with hatching that moves with the world
    ctx.strokeStyle = "#000"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(0, y0); ctx.lineTo(W, y0); ctx.stroke();
    ctx.strokeStyle = "#999"; ctx.lineWidth = 0.7;
    var x0w = cx - W / 2 / scale, x1w = cx + W / 2 / scale;
    for (var hx = Math.floor(x0w / 0.1) * 0.1; hx <= x1w + 0.1; hx += 0.1) {
      ctx.beginPath(); ctx.moveTo(X(hx), y0); ctx.lineTo(X(hx - 0.06), y0 + 0.06 * scale); ctx.stroke();
    }
    var legs = Object.keys(a.legs);
    var far = D.farSide || [];
    function isFar(leg) { return far.indexOf(leg) >= 0 ? 1 : 0; }
    // far-side legs first (behind), then swing before stance legs
    var order = legs.slice().sort(function (p, q2) {
      return (isFar(q2) - isFar(p)) || ((a.legs[p].s[k] === "1") - (a.legs[q2].s[k] === "1"));
    });
    order.forEach(function (leg, m) {
      var L = a.legs[leg], stance = L.s[k] === "1";
      ctx.setLineDash(isFar(leg) ? [5, 3] : []);
      var col = D.legColors[leg] || "#555";
      var j = [L.j[k][0] + dx, L.j[k][1]], f = [L.f[k][0] + dx, L.f[k][1]];
      var path = springPath(j, f, L.r, 6);
      ctx.strokeStyle = stance ? col : lighten(col, 0.45);
      // the first legs wider, so legs moving in unison all show (as in the figures)
      ctx.lineWidth = Math.max(3.4 - 1.1 * legs.indexOf(leg), 1.3);
      ctx.lineJoin = "miter";
      ctx.beginPath();
      path.forEach(function (p, r) { if (r === 0) ctx.moveTo(X(p[0]), Y(p[1])); else ctx.lineTo(X(p[0]), Y(p[1])); });
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.beginPath(); ctx.arc(X(f[0]), Y(f[1]), isFar(leg) ? 3.4 : 4.5, 0, 2 * Math.PI);
      ctx.fillStyle = stance ? col : "#fff"; ctx.fill();
      ctx.strokeStyle = col; ctx.lineWidth = 1.3; ctx.stroke();
    });
    A.drawnFar = order.filter(isFar);
    Object.keys(a.seg || {}).forEach(function (name) {
      var s = a.seg[name][k];
      ctx.strokeStyle = "#333"; ctx.lineWidth = 5; ctx.lineCap = "round";
      ctx.beginPath();
      for (var q = 0; q < s.length; q += 2) { if (q === 0) ctx.moveTo(X(s[q] + dx), Y(s[q + 1])); else ctx.lineTo(X(s[q] + dx), Y(s[q + 1])); }
      ctx.stroke();
    });
    ctx.fillStyle = "#333"; ctx.strokeStyle = "#000";
    if (tr.length === 2) {
      ctx.beginPath(); ctx.arc(X(tr[0] + dx), Y(tr[1]), 0.065 * scale, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    } else {
      ctx.lineWidth = 7; ctx.lineCap = "round"; ctx.strokeStyle = "#333";
      ctx.beginPath();
      for (var q2 = 0; q2 < tr.length; q2 += 2) { if (q2 === 0) ctx.moveTo(X(tr[q2] + dx), Y(tr[q2 + 1])); else ctx.lineTo(X(tr[q2] + dx), Y(tr[q2 + 1])); }
      ctx.stroke();
    }
    ctx.fillStyle = "#555"; ctx.font = "11px system-ui, sans-serif";
    ctx.fillText("t/T = " + (k / n).toFixed(2), 8, 14);
    counter.textContent = "frame " + (k + 1) + " / " + n + " · stride " + (loop + 1);
    counter.dataset.frame = String(A.total);
    counter.dataset.comX = String(tr[0] + dx);
    // the shown world rectangle [x0, x1, y0, y1] in l0 (the tests check every frame fits in it)
    counter.dataset.view = JSON.stringify([cx - W / 2 / scale, cx + W / 2 / scale, -(H - y0) / scale, y0 / scale]);
  }

  $("anim-play").addEventListener("click", function () {
    st.anim.playing = !st.anim.playing;
    $("anim-play").textContent = st.anim.playing ? "pause" : "play";
  });

  // ---- start --------------------------------------------------------------------------
  function summary() {
    var m = D.meta;
    var par = Object.keys(m.params).map(function (k) { return k + " = " + (+m.params[k].toPrecision(4)); }).join(", ");
    $("summary").textContent = m.model + (par ? " (" + par + ")" : "") + " · " + D.branches.length + " branches · " +
      m.points + " points (" + m.animated + " with animation frames) · " + D.bifurcations.length + " bifurcations" +
      (m.status && m.status !== "complete" ? " · exploration " + m.status : "");
    $("footer").textContent = "gaitatlas report of " + (m.file || "an atlas") + ", " + m.created +
      ". Units: lengths in l0, time in √(l0/g), speed in √(g l0), force in M g, energy in M g l0. " +
      "Multipliers as stored (the pattern's map). Maximal leg compression and GRF regenerated from the stored section state.";
  }

  summary();
  buildFilters();
  buildSelects();
  PLOTS.push({ div: $("plot3d"), keys: D.keys3d.slice() });
  PLOTS.push({ div: $("plot-se"), keys: ["speed", "energy"] });
  PLOTS.push({ div: $("plot-2d"), keys: st.keys2d.slice() });
  if (D.keys3d.length < 3) PLOTS[0].keys = D.keys3d.slice(0, 2);
  var T0 = performance.now(), TIMES = {};
  var ready = PLOTS.reduce(function (acc, plot, k) {
    return acc.then(function () { return draw(plot); }).then(function () { TIMES[k] = performance.now() - T0; TIMES.t0 = T0; });
  }, Promise.resolve());
  if (D.gaitGraph) {
    $("gaitgraph").hidden = false;
    GG.push({ div: $("plot-gg-sym"), sym: true });
    GG.push({ div: $("plot-gg-asym"), sym: false });
    ready = ready.then(function () {
      return GG.reduce(function (acc, plot) { return acc.then(function () { return drawGaitGraph(plot); }); },
        Promise.resolve());
    });
  }
  var first = parseHash();
  ready.then(function () {
    if (first) select(first.bid, first.idx, null, false);
    TIMES.ready = performance.now();
    document.body.dataset.ready = "1";
  });

  window.gaitatlasReport = {
    data: D, state: st, plots: PLOTS, gaitGraphPlots: GG, select: select, ready: ready,
    value: value, bifValue: bifValue, times: TIMES
  };
})();
