// Draws every plot of index.html from its Vega-Lite specification (a script element of type
// "application/json" named by the container's data-spec), as SVG. Marks each container
// data-rendered="true" when drawn, and the body data-plots-rendered="true" when all are; a plot
// that cannot be drawn says so in place and logs the error.
(function () {
  var containers = document.querySelectorAll('div.plot');
  var pending = containers.length;
  document.body.setAttribute('data-plots', String(pending));
  containers.forEach(function (el) {
    var spec = JSON.parse(document.getElementById(el.getAttribute('data-spec')).textContent);
    try {
      var view = new vega.View(vega.parse(vegaLite.compile(spec).spec),
                               { renderer: 'svg', container: el, hover: true });
      view.runAsync().then(function () {
        el.setAttribute('data-rendered', 'true');
        if (--pending === 0) document.body.setAttribute('data-plots-rendered', 'true');
      }, function (e) {
        el.innerHTML = '<p class="plot-error">This plot could not be drawn.</p>';
        console.error(e);
      });
    } catch (e) {
      el.innerHTML = '<p class="plot-error">This plot could not be drawn.</p>';
      console.error(e);
    }
  });
})();
