// wheeliekit report pages: draw the charts, sort the tables, filter rows. No request, no eval.
(function () {
  "use strict";
  if (window.Plotly) {
    document.querySelectorAll("div[data-chart=plotly]").forEach(function (el) {
      var spec = JSON.parse(document.getElementById(el.id + "-spec").textContent);
      Plotly.newPlot(el, {data: spec.data, layout: spec.layout, frames: spec.frames || [],
                          config: {responsive: true, displaylogo: false}});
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
