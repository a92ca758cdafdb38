// beltvib: mark each table container whose table is wider than the text column ("beltvib-wide"), so that
// book/_static/beltvib.css can give it a height that keeps its horizontal scrollbar on screen. Tables that
// fit are left alone (no scrolling box inside the page). Marked again after MathJax (formulas change widths)
// and on resize. Cells that hold one number do not wrap (a number broken at "e-" misreads). Loaded through _config.yml (html_js_files).
(function () {
  "use strict";
  var BOXES = ".bd-article .pst-scrollable-table-container, .bd-article div.output.text_html, " +
              ".bd-article div.output.text_markdown";
  // a number (1.2e-04, -7.5 %, 0.2412-0.2419) is never broken over two lines: its cell is marked "beltvib-num"
  var NUMBER = /^[+\-\u2212]?\d[\d.]*(e[+\-\u2212]?\d+)?( ?%)?([\-\u2013][+\-\u2212]?\d[\d.]*(e[+\-\u2212]?\d+)?( ?%)?)?$/;
  function numbers() {
    document.querySelectorAll(".bd-article td").forEach(function (td) {
      if (NUMBER.test(td.textContent.trim())) td.classList.add("beltvib-num");
    });
  }
  function mark() {
    document.querySelectorAll(BOXES).forEach(function (box) {
      if (!box.querySelector("table")) return;
      box.classList.toggle("beltvib-wide", box.scrollWidth > box.clientWidth + 1);
    });
  }
  document.addEventListener("DOMContentLoaded", function () { numbers(); mark(); });
  window.addEventListener("resize", mark);
  window.addEventListener("load", function () {
    mark();
    if (window.MathJax && window.MathJax.startup && window.MathJax.startup.promise) {
      window.MathJax.startup.promise.then(mark);
    }
  });
})();
