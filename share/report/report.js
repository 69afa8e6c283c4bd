// Every <img> loaded with pixels -> <body data-images-ok="true">; otherwise the broken ones are
// listed in data-images-broken (read back by the headless-browser test). The figures the page
// was made from are in <script id="report-data">: JSON.parse(document.getElementById(
// 'report-data').textContent).
window.addEventListener('load', function () {
  var images = document.images, loaded = 0, broken = [];
  for (var i = 0; i < images.length; i++) {
    if (images[i].complete && images[i].naturalWidth > 0) loaded++;
    else broken.push(images[i].getAttribute('src'));
  }
  document.body.setAttribute('data-images-total', String(images.length));
  document.body.setAttribute('data-images-loaded', String(loaded));
  if (broken.length) document.body.setAttribute('data-images-broken', broken.join(' '));
  document.body.setAttribute('data-images-ok', broken.length ? 'false' : 'true');
});
