// wheeliekit report pages: draw the charts, sort the tables, filter rows. No request, no eval.
(function () {
  "use strict";
  var CIRCLE = 36;

  // The chair's parts at sample k (reports/chair_drawing.py): the frame pitched by phi - phi0 about
  // the axle at (R*theta, R), the trunk by psi more about the hip; null breaks a polyline.
  function chairShapes(c, k) {
    var p = c.points, R = p.wheel_radius, theta = c.theta[k], alpha = c.phi[k] - c.phi0;
    var psi = c.psi ? c.psi[k] : 0, co = Math.cos(alpha), si = Math.sin(alpha), axle = [R * theta, R];
    function world(q) { return [axle[0] + q[0] * co + q[1] * si, axle[1] - q[0] * si + q[1] * co]; }
    function circle(centre, radius) {
      var xs = [], ys = [];
      for (var i = 0; i <= CIRCLE; i += 1) {
        var a = 2 * Math.PI * i / CIRCLE;
        xs.push(centre[0] + radius * Math.cos(a)); ys.push(centre[1] + radius * Math.sin(a));
      }
      return [xs, ys];
    }
    function lines(parts) {
      var xs = [], ys = [];
      parts.forEach(function (part, i) {
        if (i > 0) { xs.push(null); ys.push(null); }
        part.forEach(function (q) { xs.push(q[0]); ys.push(q[1]); });
      });
      return [xs, ys];
    }
    function names(list) { return list.map(function (n) { return world(p[n]); }); }
    function length(a, b) { return Math.hypot(a[0] - b[0], a[1] - b[1]); }
    var hip = p.hip, d = [Math.sin(psi), Math.cos(psi)];
    var hat = length(p.shoulder, hip), neck = length(p.head, hip);
    var wheel = circle(axle, R), spoke = [axle[0] + R * Math.sin(theta), axle[1] + R * Math.cos(theta)];
    return {
      wheel: [wheel[0].concat([null, axle[0], spoke[0]]), wheel[1].concat([null, axle[1], spoke[1]])],
      caster: circle(world(p.caster), p.caster_radius),
      frame: lines([names(["footrest", "seat_front", "seat_back", "back_top"]), [axle, world(p.seat_back)],
                    names(["seat_front", "caster"])]),
      legs: lines([names(["hip", "knee", "ankle", "toe"])]),
      trunk: lines([[world(hip), world([hip[0] + hat * d[0], hip[1] + hat * d[1]])]]),
      head: circle(world([hip[0] + neck * d[0], hip[1] + neck * d[1]]), p.head_radius)
    };
  }

  // Draws the chair at each sample of layout.meta.chair, with a play/pause button and a time slider.
  function animateChair(el, c) {
    var parts = ["wheel", "caster", "frame", "legs", "trunk", "head"], n = c.t.length;
    var shapes = c.t.map(function (_, k) { return chairShapes(c, k); });
    var lo = Infinity, hi = -Infinity, top = -Infinity;
    shapes.forEach(function (s) {
      parts.forEach(function (name) {
        s[name][0].forEach(function (x) { if (x !== null) { lo = Math.min(lo, x); hi = Math.max(hi, x); } });
        s[name][1].forEach(function (y) { if (y !== null) { top = Math.max(top, y); } });
      });
    });
    var controls = document.createElement("div"), button = document.createElement("button");
    var slider = document.createElement("input"), label = document.createElement("span");
    controls.className = "chair-controls";
    button.type = "button"; button.textContent = "play";
    slider.type = "range"; slider.min = 0; slider.max = n - 1; slider.step = 1; slider.value = 0;
    slider.setAttribute("aria-label", "time"); slider.style.width = "60%"; slider.style.verticalAlign = "middle";
    controls.append(button, slider, label);
    el.parentNode.insertBefore(controls, el.nextSibling);
    function draw(k) {
      var s = shapes[k];
      Plotly.restyle(el, {x: parts.map(function (name) { return s[name][0]; }),
                          y: parts.map(function (name) { return s[name][1]; })}, [1, 2, 3, 4, 5, 6]);
      slider.value = k;
      label.textContent = " " + c.t[k].toFixed(2) + " s" + (c.phase ? " (phase " + c.phase[k] + ")" : "");
    }
    var timer = null;
    function stop() { clearInterval(timer); timer = null; button.textContent = "play"; }
    button.addEventListener("click", function () {
      if (timer !== null) { stop(); return; }
      var k = +slider.value >= n - 1 ? 0 : +slider.value;
      button.textContent = "pause";
      timer = setInterval(function () {
        draw(k); k += 1;
        if (k >= n) { stop(); }
      }, 60);
    });
    slider.addEventListener("input", function () { stop(); draw(+slider.value); });
    Plotly.relayout(el, {"xaxis.range": [lo - 0.1, hi + 0.1], "yaxis.range": [-0.05, top + 0.1]}).then(function () {
      Plotly.restyle(el, {x: [[lo - 0.1, hi + 0.1]], y: [[0, 0]]}, [0]);
      draw(0);
    });
  }

  if (window.Plotly) {
    document.querySelectorAll("div[data-chart=plotly]").forEach(function (el) {
      var spec = JSON.parse(document.getElementById(el.id + "-spec").textContent);
      Plotly.newPlot(el, {data: spec.data, layout: spec.layout, frames: spec.frames || [],
                          config: {responsive: true, displaylogo: false}}).then(function () {
        if (spec.layout.meta && spec.layout.meta.chair) { animateChair(el, spec.layout.meta.chair); }
      });
    });
  }
  document.querySelectorAll("table.sortable").forEach(function (table) {
    table.querySelectorAll("th").forEach(function (th, col) {
      th.addEventListener("click", function () {
        var body = table.tBodies[0], rows = Array.from(body.rows);
        var asc = th.dataset.order !== "asc"; th.dataset.order = asc ? "asc" : "desc";
        rows.sort(function (a, b) {
          var x = a.cells[col].dataset.v, y = b.cells[col].dataset.v;
          var nx = parseFloat(x), ny = parseFloat(y);
          var c = (!isNaN(nx) && !isNaN(ny)) ? nx - ny : x.localeCompare(y);
          return asc ? c : -c;
        });
        rows.forEach(function (r) { body.appendChild(r); });
      });
    });
  });
  document.querySelectorAll("select[data-filter-table]").forEach(function (select) {
    var table = document.getElementById(select.dataset.filterTable), col = +select.dataset.filterCol;
    var shown = document.getElementById(select.dataset.filterTable + "-shown");
    function apply() {
      var n = 0;
      Array.from(table.tBodies[0].rows).forEach(function (r) {
        var keep = !select.value || r.cells[col].dataset.v === select.value;
        r.hidden = !keep; if (keep) { n += 1; }
      });
      if (shown) { shown.textContent = n + " rows"; }
    }
    select.addEventListener("change", apply);
    var wanted = new URLSearchParams(window.location.search).get(select.dataset.filterTable);
    if (wanted) { select.value = wanted; apply(); }
  });
})();
