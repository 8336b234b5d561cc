// Appended to a copy of a report by test_report_browser.py: once the page has loaded, record what a reader would
// see go wrong (images that did not load, elements reaching past the page's width) in a pre element, id probe.
window.addEventListener("load", function () {
  var broken = [];
  for (var i = 0; i < document.images.length; i++) {
    var img = document.images[i];
    if (!img.complete || img.naturalWidth === 0) broken.push(img.getAttribute("src"));
  }
  var limit = document.documentElement.clientWidth, wide = [];
  var all = document.body.querySelectorAll("*");
  for (var j = 0; j < all.length; j++) {
    var right = all[j].getBoundingClientRect().right;
    if (right > limit + 0.5) wide.push(all[j].tagName + (all[j].id ? "#" + all[j].id : "") + " to " + Math.round(right) + " px");
  }
  var out = document.createElement("pre");
  out.id = "probe";
  out.textContent = JSON.stringify({images: document.images.length, broken: broken, width: limit,
                                    scroll: document.documentElement.scrollWidth, wide: wide.slice(0, 10)});
  document.body.appendChild(out);
});
