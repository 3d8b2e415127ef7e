"""The pages' shared inline CSS, the one inline script and the Content-Security-Policy.

The policy allows only this script (by its hash), so a reply that slipped past escaping
still could not run code in the page.
"""

from __future__ import annotations

import base64
import hashlib

from markupsafe import Markup

__all__ = ["CSS", "VIDEO_SCRIPT", "head", "script"]

CSS = """
:root{--fg:#1d232b;--muted:#5d6b7a;--line:#d8dee6;--bg:#f6f8fa;--ok:#dff3e3;--mid:#fdf3d6;
--bad:#f9e0e0;--accent:#3b6ea8}
*{box-sizing:border-box}
body{font:14px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;color:var(--fg);
margin:0;background:#fff}
header{background:#1d2b3a;color:#fff;padding:18px 28px}
header h1{margin:0;font-size:20px;font-weight:600}
header p{margin:4px 0 0;color:#c7d3df;font-size:13px}
header a{color:#c7d3df}
main{padding:8px 28px 40px;max-width:1400px}
h2{font-size:18px;border-bottom:2px solid var(--line);padding-bottom:4px;margin-top:30px}
h3{font-size:15px;margin:22px 0 8px}
nav{font-size:13px;margin:12px 0}
nav a{margin-right:12px}
a{color:var(--accent)}
.tbl{overflow-x:auto;margin:8px 0 18px}
table{border-collapse:collapse;font-size:13px}
caption{text-align:left;font-weight:600;padding:4px 0 6px}
th,td{border:1px solid var(--line);padding:4px 8px;vertical-align:top;text-align:left}
thead th{background:var(--bg);font-weight:600}
tbody th{font-weight:500;background:#fcfcfd;white-space:nowrap}
td.ok{background:var(--ok)}td.mid{background:var(--mid)}td.bad{background:var(--bad)}
.eps{display:block;font-size:11px;margin-top:2px}
.eps a{text-decoration:none;margin-right:4px;white-space:nowrap}
.note{color:var(--muted);font-size:12px;margin:4px 0 0}
a.csv{font-weight:400;font-size:12px;margin-left:6px}
.banner{border-left:4px solid #c98a00;background:#fff7e0;padding:8px 12px;margin:12px 0}
.plots{display:flex;flex-wrap:wrap;gap:16px}
figure{margin:0;border:1px solid var(--line);padding:8px;background:#fff}
figure img{max-width:min(100%,760px);height:auto;display:block}
figcaption{font-size:12px;color:var(--muted);margin-top:4px;max-width:880px}
pre{background:var(--bg);border:1px solid var(--line);padding:8px 10px;overflow-x:auto;
white-space:pre-wrap;word-break:break-word;font:12px/1.4 ui-monospace,Menlo,Consolas,monospace;
margin:4px 0 10px}
pre.err{background:var(--bad)}
.msg{border:1px solid var(--line);border-radius:6px;margin:10px 0;padding:6px 12px}
.msg.assistant{background:#f3f7fc}
.role{font-size:11px;text-transform:uppercase;letter-spacing:.05em;color:var(--muted)}
.kv{display:grid;grid-template-columns:max-content 1fr;gap:2px 14px;font-size:13px}
.kv dt{color:var(--muted)}.kv dd{margin:0}
.verdicts{display:flex;gap:16px;flex-wrap:wrap}
.verdict{border:1px solid var(--line);border-radius:6px;padding:8px 14px;min-width:260px}
.verdict.ok{background:var(--ok)}.verdict.bad{background:var(--bad)}
video{max-width:640px;width:100%;background:#000;display:block}
video[data-state=error]{outline:3px solid #c44e52}
.strip{display:flex;gap:4px;overflow-x:auto;margin:8px 0}.strip img{height:120px;width:auto}
.gallery{display:grid;grid-template-columns:repeat(auto-fill,minmax(250px,1fr));gap:10px}
.card{display:block;border:1px solid var(--line);border-radius:6px;padding:4px;
text-decoration:none;color:var(--fg);font-size:12px}
.card.ok{border-color:#4f9a56}.card.bad{border-color:#c44e52}
.card img{width:100%;height:auto;display:block}
.nothumb{height:90px;display:flex;align-items:center;justify-content:center;background:var(--bg)}
details{margin:6px 0}summary{cursor:pointer;color:var(--accent)}
"""

VIDEO_SCRIPT = (
    "document.querySelectorAll('video').forEach(function(v){"
    "function s(x){v.setAttribute('data-state',x);}"
    "if(v.readyState>=2){s('loaded');}"
    "v.addEventListener('loadeddata',function(){s('loaded');});"
    "v.addEventListener('error',function(){s('error');},true);});"
    "window.addEventListener('load',function(){"
    "document.querySelectorAll('img').forEach(function(i){"
    "i.setAttribute('data-state',i.complete&&i.naturalWidth>0?'loaded':'error');});"
    "var e=document.documentElement;"
    "e.setAttribute('data-fits',e.scrollWidth<=e.clientWidth+1?'yes':'no');});"
)
_HASH = base64.b64encode(hashlib.sha256(VIDEO_SCRIPT.encode()).digest()).decode()
_CSP = (
    "default-src 'none'; img-src 'self' data: file:; media-src 'self' file:; "
    f"style-src 'unsafe-inline'; script-src 'sha256-{_HASH}'; base-uri 'none'; form-action 'none'"
)


def head(title: str) -> Markup:
    """The <head> of every report page."""
    return Markup(
        '<head><meta charset="utf-8"><meta http-equiv="Content-Security-Policy" content="{}">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        "<title>{}</title><style>{}</style></head>"
    ).format(_CSP, title, Markup(CSS))


def script() -> Markup:
    return Markup("<script>{}</script>").format(Markup(VIDEO_SCRIPT))
