// compare.html's viewer. The renders are in the page's JSON block (report-data) as linear
// half-float RGB; they are tone-mapped here (2^exposure × value, then the sRGB curve, as
// relief's PNGs at exposure 0) and drawn on one canvas: A left of the split, B right of it,
// one zoom and pan for both, pixelated when zoomed in. The URL's #hash may set the state
// (#a=bump&b=displacement&split=50&exposure=1&overlay=flip&zoom=2); after each load the page
// records what the canvas shows in <body data-viewer-*> (read back by the browser test).
(function () {
  'use strict';
  var data = JSON.parse(document.getElementById('report-data').textContent);
  var W = data.width, H = data.height;
  var canvas = document.getElementById('view-canvas');
  var ctx = canvas.getContext('2d');
  var $ = function (id) { return document.getElementById(id); };

  function bytesFromBase64(text) {
    var bin = atob(text), out = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }

  // Every half float's value, indexed by its bits.
  var halfValues = new Float32Array(65536);
  for (var bits = 0; bits < 65536; bits++) {
    var sign = bits & 0x8000 ? -1 : 1, e = (bits >> 10) & 31, m = bits & 1023;
    halfValues[bits] = e === 0 ? sign * m * Math.pow(2, -24)
                     : e === 31 ? (m ? NaN : sign * Infinity)
                     : sign * (1 + m / 1024) * Math.pow(2, e - 15);
  }

  var layers = data.layers.map(function (l) {
    var b = bytesFromBase64(l.rgb);
    return {
      name: l.name,
      rgb: new Uint16Array(b.buffer, 0, W * H * 3),  // little-endian, as written
      flip: l.flip === null ? null : bytesFromBase64(l.flip),
      mismatch: l.mismatch === null ? null : bytesFromBase64(l.mismatch)
    };
  });

  var state = { a: layers.length > 1 ? 1 : 0, b: 0, split: 0.5, exposure: 0, overlay: 'none',
                scale: 1, ox: 0, oy: 0 };

  function srgbByte(v) {
    if (!(v > 0)) return 0;  // negative and NaN
    var s = v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055;
    return s >= 1 ? 255 : Math.floor(s * 255 + 0.5);
  }

  // 2^exposure × value through the sRGB curve, for every half value at once: a lookup table.
  var toneCache = { exposure: null, table: null };
  function toneTable() {
    if (toneCache.exposure !== state.exposure) {
      var gain = Math.pow(2, state.exposure), t = new Uint8Array(65536);
      for (var i = 0; i < 65536; i++) t[i] = srgbByte(gain * halfValues[i]);
      toneCache = { exposure: state.exposure, table: t };
    }
    return toneCache.table;
  }

  var mismatchColours = [null, [255, 0, 217], [0, 230, 255], [255, 217, 0]];

  // Layer i as display pixels, with the chosen overlay, on an offscreen canvas of W × H.
  var pictures = {};
  function picture(i) {
    var key = i + '|' + state.exposure + '|' + state.overlay;
    if (pictures[key]) return pictures[key];
    var layer = layers[i], table = toneTable();
    var off = document.createElement('canvas');
    off.width = W;
    off.height = H;
    var octx = off.getContext('2d'), img = octx.createImageData(W, H), px = img.data;
    var flip = state.overlay === 'flip' && layer.flip, mm = state.overlay === 'mismatch';
    for (var p = 0; p < W * H; p++) {
      var o = p * 4;
      if (flip) {
        var c = data.magma[layer.flip[p]];
        px[o] = c[0]; px[o + 1] = c[1]; px[o + 2] = c[2];
      } else {
        var dim = mm ? 0.55 : 1;
        px[o] = table[layer.rgb[p * 3]] * dim;
        px[o + 1] = table[layer.rgb[p * 3 + 1]] * dim;
        px[o + 2] = table[layer.rgb[p * 3 + 2]] * dim;
        var m = mm && layer.mismatch ? layer.mismatch[p] : 0;
        if (m) { px[o] = mismatchColours[m][0]; px[o + 1] = mismatchColours[m][1];
                 px[o + 2] = mismatchColours[m][2]; }
      }
      px[o + 3] = 255;
    }
    octx.putImageData(img, 0, 0);
    pictures = {};  // keep only what is on screen now: a picture is 4 bytes per pixel
    pictures[key] = off;
    return off;
  }

  function drawPicture(pic, x0, x1) {
    ctx.save();
    ctx.beginPath();
    ctx.rect(x0, 0, x1 - x0, canvas.height);
    ctx.clip();
    ctx.imageSmoothingEnabled = false;
    ctx.setTransform(state.scale, 0, 0, state.scale, state.ox, state.oy);
    ctx.drawImage(pic, 0, 0);
    ctx.restore();
  }

  function draw() {
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#222';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    var split = Math.round(state.split * canvas.width);
    // Making one picture forgets the others; keep both sides' in the cache.
    var pa = picture(state.a), pb = picture(state.b);
    pictures = {};
    pictures[state.a + '|' + state.exposure + '|' + state.overlay] = pa;
    pictures[state.b + '|' + state.exposure + '|' + state.overlay] = pb;
    if (split > 0) drawPicture(pa, 0, split);
    if (split < canvas.width) drawPicture(pb, split, canvas.width);
    if (split > 0 && split < canvas.width) {
      ctx.fillStyle = '#fff';
      ctx.fillRect(split - 1, 0, 2, canvas.height);
    }
    $('view-zoom').textContent = (state.scale >= 1 ? state.scale.toFixed(state.scale % 1 ? 2 : 0)
                                 : state.scale.toFixed(3)) + '\u00d7';
    syncControls();
  }

  function syncControls() {
    $('view-a').value = String(state.a);
    $('view-b').value = String(state.b);
    $('view-split').value = String(Math.round(state.split * 100));
    $('view-exposure').value = String(state.exposure);
    $('view-exposure-value').textContent = (state.exposure >= 0 ? '+' : '') + state.exposure;
    $('view-overlay').value = state.overlay;
    var buttons = $('view-buttons').children;
    for (var i = 0; i < buttons.length; i++) buttons[i].className = i === state.a ? 'on' : '';
  }

  function sizeCanvas() {
    var width = Math.max(200, $('viewer').clientWidth);
    var height = Math.max(200, Math.min(Math.round(window.innerHeight * 0.7),
                                        Math.round(width * H / W)));
    canvas.width = width;
    canvas.height = height;
  }

  // Whole image in view; an integer scale when it fits at 1:1 or more, so pixels stay square.
  function fit() {
    var s = Math.min(canvas.width / W, canvas.height / H);
    state.scale = s >= 1 ? Math.floor(s) : s;
    state.ox = Math.round((canvas.width - W * state.scale) / 2);
    state.oy = Math.round((canvas.height - H * state.scale) / 2);
  }

  function zoomAbout(factor, mx, my) {
    var s = Math.min(64, Math.max(0.05, state.scale * factor));
    if (s > 1) s = Math.round(s);  // pixel-exact blocks when zoomed in
    if (s === state.scale && factor !== 1) s = Math.min(64, Math.max(0.05, state.scale + (factor > 1 ? 1 : -1)));
    state.ox = mx - (mx - state.ox) * s / state.scale;
    state.oy = my - (my - state.oy) * s / state.scale;
    state.scale = s;
    draw();
  }

  function showPixel(mx, my) {
    var x = Math.floor((mx - state.ox) / state.scale), y = Math.floor((my - state.oy) / state.scale);
    if (x < 0 || y < 0 || x >= W || y >= H) { $('view-pixel').textContent = '\u00a0'; return; }
    var layer = layers[mx < state.split * canvas.width ? state.a : state.b], p = y * W + x;
    var v = [0, 1, 2].map(function (c) { return halfValues[layer.rgb[p * 3 + c]].toFixed(4); });
    var text = layer.name + ' (' + x + ', ' + y + ') RGB ' + v.join(' ');
    if (layer.flip) text += '  FLIP ' + (layer.flip[p] / 255).toFixed(3);
    $('view-pixel').textContent = text;
  }

  function layerIndex(name) {
    for (var i = 0; i < layers.length; i++) if (layers[i].name === name) return i;
    return -1;
  }

  function readHash() {
    var params = new URLSearchParams(location.hash.replace(/^#/, ''));
    if (params.has('a') && layerIndex(params.get('a')) >= 0) state.a = layerIndex(params.get('a'));
    if (params.has('b') && layerIndex(params.get('b')) >= 0) state.b = layerIndex(params.get('b'));
    var split = Number(params.get('split'));  // a percentage; anything else keeps the default
    if (params.has('split') && isFinite(split)) state.split = Math.min(1, Math.max(0, split / 100));
    if (params.has('exposure')) state.exposure = Number(params.get('exposure')) || 0;
    if (['none', 'flip', 'mismatch'].indexOf(params.get('overlay')) >= 0)
      state.overlay = params.get('overlay');
    if (params.has('zoom')) {
      state.scale = Math.max(0.05, Number(params.get('zoom')) || 1);
      state.ox = Math.round((canvas.width - W * state.scale) / 2);
      state.oy = Math.round((canvas.height - H * state.scale) / 2);
    }
  }

  // What the canvas shows, for the browser test: a checksum and the non-black pixel count.
  function recordCanvas() {
    var px = ctx.getImageData(0, 0, canvas.width, canvas.height).data, sum = 0, lit = 0;
    for (var i = 0; i < px.length; i += 4) {
      sum = (sum * 31 + px[i] * 65536 + px[i + 1] * 256 + px[i + 2]) >>> 0;
      if (px[i] || px[i + 1] || px[i + 2]) lit++;
    }
    var body = document.body;
    body.setAttribute('data-viewer-layers', String(layers.length));
    body.setAttribute('data-viewer-a', layers[state.a].name);
    body.setAttribute('data-viewer-checksum', String(sum));
    body.setAttribute('data-viewer-lit', String(lit));
    body.setAttribute('data-viewer-pixels', String(canvas.width * canvas.height));
    body.setAttribute('data-viewer-ready', 'true');
  }

  function fillControls() {
    ['view-a', 'view-b'].forEach(function (id) {
      layers.forEach(function (l, i) {
        var option = document.createElement('option');
        option.value = String(i);
        option.textContent = l.name + (i === 0 ? ' (reference)' : '');
        $(id).appendChild(option);
      });
    });
    layers.forEach(function (l, i) {
      var button = document.createElement('button');
      button.type = 'button';
      button.textContent = (i < 9 ? i + 1 + ' ' : '') + l.name;
      button.addEventListener('click', function () { state.a = i; draw(); });
      $('view-buttons').appendChild(button);
    });
  }

  function listen() {
    $('view-a').addEventListener('change', function () { state.a = Number(this.value); draw(); });
    $('view-b').addEventListener('change', function () { state.b = Number(this.value); draw(); });
    $('view-split').addEventListener('input', function () {
      state.split = Number(this.value) / 100; draw();
    });
    $('view-exposure').addEventListener('input', function () {
      state.exposure = Number(this.value); draw();
    });
    $('view-overlay').addEventListener('change', function () { state.overlay = this.value; draw(); });
    $('view-fit').addEventListener('click', function () { fit(); draw(); });
    $('view-one').addEventListener('click', function () {
      zoomAbout(1 / state.scale, canvas.width / 2, canvas.height / 2);
    });
    canvas.addEventListener('wheel', function (e) {
      e.preventDefault();
      var r = canvas.getBoundingClientRect();
      zoomAbout(e.deltaY < 0 ? 1.25 : 0.8, e.clientX - r.left, e.clientY - r.top);
    }, { passive: false });
    var drag = null;
    canvas.addEventListener('pointerdown', function (e) {
      drag = { x: e.clientX, y: e.clientY, ox: state.ox, oy: state.oy };
      canvas.setPointerCapture(e.pointerId);
      canvas.classList.add('dragging');
    });
    canvas.addEventListener('pointermove', function (e) {
      var r = canvas.getBoundingClientRect();
      if (drag) {
        state.ox = drag.ox + e.clientX - drag.x;
        state.oy = drag.oy + e.clientY - drag.y;
        draw();
      }
      showPixel(e.clientX - r.left, e.clientY - r.top);
    });
    canvas.addEventListener('pointerup', function () { drag = null; canvas.classList.remove('dragging'); });
    document.addEventListener('keydown', function (e) {
      if (e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') return;
      var n = Number(e.key);
      if (n >= 1 && n <= layers.length && n <= 9) { state.a = n - 1; draw(); }
      else if (e.key === ' ') { var t = state.a; state.a = state.b; state.b = t; draw(); e.preventDefault(); }
      else if (e.key === 'f') { fit(); draw(); }
      else if (e.key === '0') zoomAbout(1 / state.scale, canvas.width / 2, canvas.height / 2);
    });
    window.addEventListener('hashchange', function () { readHash(); draw(); recordCanvas(); });
    // A new window size keeps the zoom and the image point at the canvas's centre.
    window.addEventListener('resize', function () {
      var cx = (canvas.width / 2 - state.ox) / state.scale;
      var cy = (canvas.height / 2 - state.oy) / state.scale;
      sizeCanvas();
      state.ox = Math.round(canvas.width / 2 - cx * state.scale);
      state.oy = Math.round(canvas.height / 2 - cy * state.scale);
      draw();
    });
  }

  fillControls();
  sizeCanvas();
  fit();
  readHash();
  listen();
  draw();
  recordCanvas();
})();
