"""The report's page, index.html: a title with the run folder's name, when
and from which commit it was made, then each section's Markdown (Debian's
python3-markdown with its tables extension) and figures. One file: no server,
no external resources, images by relative path."""
import html
import os
import re
import subprocess
import time

import markdown

from ..paths import ROOT


PAGE_CSS = """
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif;
       color: #222; background: #fff; max-width: 1200px; margin: 0 auto; padding: 12px 24px 48px; }
h1 { font-size: 1.6em; margin: 0.3em 0 0.1em; overflow-wrap: anywhere; }
h2 { font-size: 1.25em; margin: 1.8em 0 0.5em; padding-bottom: 0.2em; border-bottom: 1px solid #ccc;
     overflow-wrap: anywhere; }
h3 { font-size: 1.05em; margin: 1.2em 0 0.4em; }
.meta { color: #555; font-size: 0.9em; margin: 0.2em 0; }
nav { font-size: 0.9em; margin: 0.8em 0; }
nav a { margin-right: 1.2em; }
a { color: #1a5fb4; }
code { font-family: ui-monospace, Menlo, Consolas, monospace; font-size: 0.92em;
       background: #f2f2f2; padding: 0 3px; border-radius: 3px; }
.wide { overflow-x: auto; margin: 0.6em 0 1em; }
table { border-collapse: collapse; font-size: 13px; }
th, td { border: 1px solid #ddd; padding: 2px 7px; text-align: left; }
td { white-space: nowrap; }
th { background: #f0f0f0; vertical-align: bottom; min-width: 3em; }
tbody tr:nth-child(even) td { background: #fafafa; }
td.n { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1.2em 0 1.6em; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid #e4e4e4; }
figcaption { font-size: 0.9em; color: #444; margin-top: 0.35em; }
.note { background: #fff8e0; border: 1px solid #e8d9a0; padding: 6px 10px; }
"""


NUMERIC_CELL = re.compile(r"<td>([-\u2014\d.,\[\] \u00b7%]+)</td>")


def escaped(md):
    """md with '<', '>' and '"' outside `code` spans as entities: the text comes
    from run files, and Markdown passes raw HTML through (code spans it
    escapes itself)."""
    parts = md.split("`")
    return "`".join(html.escape(p, quote=True).replace("&amp;", "&").replace("&#x27;", "'")
                    if i % 2 == 0 else p for i, p in enumerate(parts))


def section_html(md):
    """(heading, body) of one section's Markdown: its first heading apart (None
    without one), the other headings one level below the page's sections, tables
    scrollable and their numeric cells right-aligned."""
    lines = md.strip("\n").splitlines()
    heading = None
    if lines and lines[0].startswith("#"):
        heading = lines.pop(0).lstrip("#").strip()
    text = "\n".join(re.sub(r"^#+\s*", "### ", ln) if ln.startswith("#") else ln for ln in lines)
    body = markdown.markdown(escaped(text), extensions=["tables"])
    body = body.replace("<table>", '<div class="wide"><table>').replace("</table>",
                                                                      "</table></div>")
    body = re.sub(r"</t([dh])>\n<t", r"</t\1><t", body)  # a table row on one line
    return heading, NUMERIC_CELL.sub(r'<td class="n">\1</td>', body)


def inline_html(md):
    """One line of Markdown (a title) as HTML, without its paragraph."""
    out = markdown.markdown(escaped(md))
    return out[3:-4] if out.startswith("<p>") and out.endswith("</p>") else out


def code_commit():
    """(commit, whether the report's code differs from it) of the repository
    the report is in; None where git or the repository is missing."""
    try:
        head = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short=12", "HEAD"],
                              capture_output=True, text=True, timeout=10)
        if head.returncode != 0 or not head.stdout.strip():
            return None
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--",
                                "launch/report.py", "launch/mtqlib"],
                               capture_output=True, text=True, timeout=10)
        return head.stdout.strip(), bool(dirty.stdout.strip())
    except (OSError, subprocess.SubprocessError):
        return None


def figure_html(out, name, caption, refresh):
    src = html.escape(name, quote=True)
    if refresh:  # a page that reloads fetches the figures anew, not from a cache
        try:
            src += "?v=%d" % os.stat(os.path.join(out, name)).st_mtime_ns
        except OSError:
            pass
    return (f'<figure id="fig-{html.escape(name[:-4], quote=True)}"><a href="{src}">'
            f'<img src="{src}" alt="{html.escape(name, quote=True)}"></a>'
            f"<figcaption><strong>{html.escape(name)}</strong>: {html.escape(caption)}"
            "</figcaption></figure>")


def write_page(run, out, sections, refresh=None, facts=()):
    """out/index.html: a title with the run folder's name, when it was made and
    the commit of the code that made it, then each section (key, title,
    markdown or None, [(figure, caption)]) in order. With refresh (seconds),
    the page reloads itself. Written whole or not at all."""
    name = os.path.basename(os.path.normpath(os.path.abspath(run)))
    commit = code_commit()
    made = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    meta = [f"Made {made} by <code>launch/mtq report</code>" + (
        f" at commit <code>{html.escape(commit[0])}</code>" +
        (" (its report code changed since)" if commit[1] else "") if commit else "") +
        ", from the run's files only."]
    meta += [html.escape(f) for f in facts]
    if refresh:
        meta.append(f"Remade every {refresh:g} s (<code>--follow</code>); this page reloads "
                    "itself.")
    body, nav = [], []
    for key, title, md, figures in sections:
        heading, text = section_html(md) if md else (None, "")
        if not text and not figures:
            continue
        title = heading or title
        nav.append(f'<a href="#{key}">{html.escape(title.split(":")[0])}</a>')
        body.append(f'<section id="{key}"><h2>{inline_html(title)}</h2>\n{text}')
        body += [figure_html(out, f, c, refresh) for f, c in figures]
        body.append("</section>")
    if os.path.exists(os.path.join(out, "summary.md")) and any(s[2] for s in sections):
        nav.append('<a href="summary.md">summary.md (the tables as text)</a>')
    page = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
            '<meta name="viewport" content="width=device-width, initial-scale=1">']
    if refresh:
        page.append(f'<meta http-equiv="refresh" content="{max(1, round(refresh))}">')
    page += [f"<title>Report: {html.escape(name)}</title>", f"<style>{PAGE_CSS}</style>",
             "</head><body>", f"<h1>Report: {html.escape(name)}</h1>"]
    page += [f'<p class="meta">{m}</p>' for m in meta]
    if nav:
        page.append("<nav>" + " ".join(nav) + "</nav>")
    page += body + ["</body></html>", ""]
    path = os.path.join(out, "index.html")
    with open(path + ".tmp", "w", encoding="utf-8") as f:
        f.write("\n".join(page))
    os.replace(path + ".tmp", path)
    return path
