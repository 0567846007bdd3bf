"""What report.html carries besides its text: plotly.js deflated, the loader that inflates it, the style sheet.

plotly.js (4.8 MB) and the 3D view's arrays travel deflate-compressed and
base64-encoded inside the page and are inflated by the browser's own
``DecompressionStream`` (:data:`LOADER`); nothing is fetched from a network.
"""

from __future__ import annotations

import base64
import functools
import json
import zlib
from typing import Any

ZLEVEL = 6
"""Deflate level of what the page carries compressed."""


@functools.cache
def plotly_js_deflated() -> str:
    """plotly.min.js from the installed plotly package, deflated and base64-encoded (computed once per process)."""
    from plotly.offline import get_plotlyjs

    return base64.b64encode(zlib.compress(get_plotlyjs().encode("utf-8"), ZLEVEL)).decode("ascii")


LOADER = """
(function () {
  var el = document.getElementById('view3d');
  function say(msg) { el.innerHTML = '<p class="warn">' + msg + '</p>'; }
  if (typeof DecompressionStream === 'undefined') {
    say('The 3D view needs a browser with DecompressionStream (Chrome 80+, Firefox 113+, Safari 16.4+).');
    return;
  }
  function bytes(id) {
    var s = atob(document.getElementById(id).textContent.replace(/\\s+/g, ''));
    var b = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) b[i] = s.charCodeAt(i);
    return b;
  }
  function inflate(id) {
    return new Response(new Blob([bytes(id)]).stream().pipeThrough(new DecompressionStream('deflate'))).arrayBuffer();
  }
  Promise.all([inflate('plotly-js'), inflate('scene-data')]).then(function (r) {
    var script = document.createElement('script');
    script.textContent = new TextDecoder().decode(r[0]);
    document.head.appendChild(script);
    var spec = JSON.parse(document.getElementById('scene-spec').textContent);
    var types = {f4: Float32Array, u2: Uint16Array, u4: Uint32Array};
    var arrays = spec.arrays.map(function (a) { return new types[a[0]](r[1], a[1], a[2]); });
    function fill(o) {
      if (Array.isArray(o)) return o.map(fill);
      if (o && typeof o === 'object') {
        if ('$a' in o) return arrays[o['$a']];
        var out = {};
        for (var k in o) out[k] = fill(o[k]);
        return out;
      }
      return o;
    }
    el.textContent = '';
    return Plotly.newPlot(el, fill(spec.data), spec.layout, spec.config);
  }).catch(function (e) { say('The 3D view could not be drawn: ' + e); });
})();
"""


def b64_block(tag_id: str, data: str) -> str:
    """A script block of base64 text (in lines of 4096 characters) that the loader reads by its id."""
    lines = "\n".join(data[i:i + 4096] for i in range(0, len(data), 4096))
    return f'<script type="application/octet-stream" id="{tag_id}">\n{lines}\n</script>'


def json_block(tag_id: str, value: Any) -> str:
    """A script block of compact JSON, safe inside the page (no ``</`` in it)."""
    text = json.dumps(value, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    return f'<script type="application/json" id="{tag_id}">{text}</script>'


CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0 auto;max-width:1200px;padding:16px;color:#222}
h1{font-size:22px}h2{font-size:17px;border-bottom:1px solid #ddd;padding-bottom:4px;margin-top:28px}
table{border-collapse:collapse;font-size:13px;margin:8px 0}th,td{border:1px solid #ddd;padding:3px 8px;text-align:right}
th{background:#f4f4f4}td:first-child{text-align:left}.fail{background:#fde0dd}.ok{background:#e5f5e0}.warn{color:#a50f15}
img{max-width:100%;border:1px solid #eee;margin:6px 0}.note{color:#555;font-size:13px}
.headline{font-size:17px;padding:8px 12px;border-left:6px solid #1a9850;background:#f3faf1}
.headline.fails{border-color:#d73027;background:#fdf0ee}.headline.mixed{border-color:#fdae61;background:#fff8ec}details{margin:8px 0}summary{cursor:pointer;font-weight:600}
"""
"""The page's style sheet."""
