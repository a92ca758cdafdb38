// beltvib: mark each table container whose table is wider than the text column ("beltvib-wide"), so that
// book/_static/beltvib.css can give it a height that keeps its horizontal scrollbar on screen. Tables that
// fit are left alone (no scrolling box inside the page). Marked again after MathJax (formulas change widths)
// and on resize. Loaded through _config.yml (html_js_files).
(function () {
  "use strict";
  var BOXES = ".bd-article .pst-scrollable-table-container, .bd-article div.output.text_html, " +
              ".bd-article div.output.text_markdown";
  function mark() {
    document.querySelectorAll(BOXES).forEach(function (box) {
      if (!box.querySelector("table")) return;
      box.classList.toggle("beltvib-wide", box.scrollWidth > box.clientWidth + 1);
    });
  }
  document.addEventListener("DOMContentLoaded", mark);
  window.addEventListener("resize", mark);
  window.addEventListener("load", function () {
    mark();
    if (window.MathJax && window.MathJax.startup && window.MathJax.startup.promise) {
      window.MathJax.startup.promise.then(mark);
    }
  });
})();
