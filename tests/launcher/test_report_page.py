"""launch/report.py's page, RUN/report/index.html: every figure it made shown
on it (checked in headless Chromium, with a broken image as the negative
control), its text escaped, and `--follow` remaking it with a reload until
SIGINT or SIGTERM, which end it with 0."""
import html
import json
import os
import re
import shutil
import signal
import subprocess
import sys
from html.parser import HTMLParser

import pytest

from conftest import LAUNCH, MTQ, REPO, wait_until

REPORT = os.path.join(LAUNCH, "report.py")
DATA = os.path.join(REPO, "docs", "results", "hard-lives-strong")
ROW = {"task": "drawer-close", "method": "mt-qwale", "masking": "off", "seed": 3,
       "success": True, "steps": 120, "steps_to_success": 120, "wall_s": 1.5}


def matplotlib_python():
    for py in (sys.executable, "/usr/bin/python3"):
        if os.path.exists(py) and subprocess.run([py, "-c", "import matplotlib"],
                                                 capture_output=True).returncode == 0:
            return py
    pytest.skip("no matplotlib (python3-matplotlib)")


def chromium():
    path = shutil.which("chromium")
    if path is None and os.access("/usr/bin/chromium", os.X_OK):
        path = "/usr/bin/chromium"
    if path is None:
        pytest.skip("chromium not installed (apt-get install chromium)")
    return path


def write_lives(run, rows):
    os.makedirs(os.path.join(run, "results"), exist_ok=True)
    with open(os.path.join(run, "results", "lives.jsonl"), "w") as f:
        f.write("".join(json.dumps(r) + "\n" for r in rows))


class Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.srcs = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.srcs.append(dict(attrs).get("src"))


def img_srcs(page):
    p = Images()
    p.feed(page)
    return p.srcs


# Written into a copy of the page beside it (so that its relative paths are the
# page's): once the page has loaded (every image loaded or failed), each
# image's src and naturalWidth (0: not loaded) and the page's height.
CHECK = """<script>
window.addEventListener("load", function () {
  var out = ["height " + document.documentElement.scrollHeight];
  for (var i = 0; i < document.images.length; i++) {
    var im = document.images[i];
    out.push((im.complete ? im.naturalWidth : -1) + " " + im.getAttribute("src"));
  }
  var pre = document.createElement("pre");
  pre.id = "img-check";
  pre.textContent = out.join("\\n");
  document.body.appendChild(pre);
});
</script>"""


def chromium_argv(exe, tmp_path):
    return [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
            "--no-first-run", "--user-data-dir=" + str(tmp_path / "chromium-profile")]


def loaded_images(exe, tmp_path, page_path, variant=lambda page: page):
    """([(naturalWidth, src)] of every <img> of the page, its height in px) as
    headless Chromium loads a copy of it (variant(page) + CHECK) from file://."""
    with open(page_path, encoding="utf-8") as f:
        page = variant(f.read())
    assert "</body>" in page
    check = os.path.join(os.path.dirname(page_path), "image-check.html")
    with open(check, "w", encoding="utf-8") as f:
        f.write(page.replace("</body>", CHECK + "</body>"))
    try:
        p = subprocess.run(chromium_argv(exe, tmp_path) + [
            "--virtual-time-budget=5000", "--dump-dom", "file://" + check],
            capture_output=True, text=True, timeout=120)
    finally:
        os.remove(check)
    m = re.search(r'<pre id="img-check">(.*?)</pre>', p.stdout, re.S)
    assert m, "the page's load event never came (rc %d): %s" % (p.returncode, p.stderr[-2000:])
    lines = html.unescape(m.group(1)).splitlines()
    assert lines[0].startswith("height ")
    images = [(int(w), src) for w, src in (ln.split(" ", 1) for ln in lines[1:])]
    assert [src for _, src in images] == img_srcs(page)  # each <img> of the page, in order
    return images, int(lines[0].split()[1])


def test_report_page_shows_every_figure_it_made_in_chromium(tmp_path):
    py = matplotlib_python()
    exe = chromium()
    run = tmp_path / "hard-lives-strong"
    # The committed run folder without its report: every figure is made anew.
    shutil.copytree(DATA, run, ignore=lambda d, names: ["report"] if d == DATA else [])
    p = subprocess.run([py, REPORT, str(run)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    out = run / "report"
    page_path = str(out / "index.html")
    page = (out / "index.html").read_text()

    # The page: a title with the folder's name, the sections in the order of
    # summary.md, every figure made (and only those) with a caption, no reload,
    # nothing from outside the folder.
    assert "<title>Report: hard-lives-strong</title>" in page
    assert "<h1>Report: hard-lives-strong</h1>" in page
    assert re.search(r"Made \d{4}-\d\d-\d\d \d\d:\d\d:\d\d", page)
    heads = [page.index(h) for h in ("<h2>Single-life summary", "<h2>The screen</h2>",
                                     "<h2>Statistics</h2>", "<h2>End-effector paths</h2>")]
    assert heads == sorted(heads)
    summary = (out / "summary.md").read_text()
    assert summary.index("## The screen") < summary.index("## Statistics")
    # the screen's table, its numbers right-aligned
    assert '<td>push</td><td class="n">200</td><td class="n">111</td>' in page
    made = sorted(n for n in os.listdir(out) if n.endswith(".png"))
    assert made == ["steps_to_success.png", "success_rate.png", "survival.png",
                    "trajectories_off.png"]
    assert sorted(img_srcs(page)) == made
    assert page.count("<figcaption>") == len(made)
    assert "http-equiv" not in page
    assert not re.search(r'(src|href)="(https?:|//|/)', page)

    images, height = loaded_images(exe, tmp_path, page_path)
    assert [src for w, src in images if w <= 0] == [], images
    assert len(images) == len(made)

    # The negative control, through the same check: a page with one image
    # that is not there (and the others by src?v=..., as a following page has them).
    def broken(page):
        page = re.sub(r'src="([^"]+\.png)"', r'src="\1?v=1"', page)
        return page.replace("</h1>", '</h1><img src="no-such-figure.png" alt="missing">', 1)
    images_b, _ = loaded_images(exe, tmp_path, page_path, broken)
    assert [src for w, src in images_b if w <= 0] == ["no-such-figure.png"], images_b
    assert len(images_b) == len(made) + 1

    # The whole page as it shows, kept for a person to look at.
    shot = tmp_path / "report_page.png"
    p = subprocess.run(chromium_argv(exe, tmp_path) + [
        "--window-size=1280,%d" % min(max(height, 800), 16000), "--screenshot=" + str(shot),
        "file://" + page_path], capture_output=True, text=True, timeout=120)
    assert shot.exists() and shot.stat().st_size > 10000, p.stderr[-2000:]
    if os.environ.get("MTQ_TEST_ARTIFACTS"):
        os.makedirs(os.environ["MTQ_TEST_ARTIFACTS"], exist_ok=True)
        shutil.copy(shot, os.path.join(os.environ["MTQ_TEST_ARTIFACTS"], "report_page.png"))


def test_report_page_escapes_the_text_of_the_files(tmp_path):
    py = matplotlib_python()
    odd = '<script>alert("x")</script> & co'
    write_lives(str(tmp_path), [dict(ROW, task=odd), dict(ROW, task=odd, method="mt-sac-finetune",
                                                           success=False, steps_to_success=None)])
    p = subprocess.run([py, REPORT, str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    page = (tmp_path / "report" / "index.html").read_text()
    assert "<script>" not in page and "alert(\"x\")" not in page
    assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt; &amp; co" in page


LIVES = [ROW, dict(ROW, method="mt-sac-finetune", steps_to_success=300, steps=300)]


def follow(spawn, tmp_path, argv):
    log = tmp_path / "follow.out"
    with open(log, "w") as f:
        return spawn(argv, stdout=f, stderr=subprocess.STDOUT), log


def made_from_lives(page):
    return page.exists() and "Single-life summary" in page.read_text()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_follow_remakes_the_page_with_a_reload_until_a_signal_then_exits_0(spawn, tmp_path, sig):
    py = matplotlib_python()
    run = tmp_path / "run"
    run.mkdir()
    page = run / "report" / "index.html"
    p, log = follow(spawn, tmp_path, [py, REPORT, str(run), "--follow", "1"])
    # A run just started, nothing to draw yet: a page that says so, and reloads.
    assert wait_until(lambda: page.exists() and "No report yet" in page.read_text(), timeout=60), \
        log.read_text()
    assert '<meta http-equiv="refresh" content="1">' in page.read_text()
    # Lives come: the next remake draws them, and the page still reloads.
    write_lives(str(run), LIVES)
    assert wait_until(lambda: made_from_lives(page), timeout=90), log.read_text()
    text = page.read_text()
    assert '<meta http-equiv="refresh" content="1">' in text
    assert "this page reloads itself" in text
    assert re.search(r'<img src="success_rate\.png\?v=\d+"', text)
    assert wait_until(lambda: " made; next in 1 s" in log.read_text(), timeout=30)
    os.kill(p.pid, sig)
    assert p.wait(timeout=60) == 0, log.read_text()
    assert "report: stopped (%s)" % sig.name in log.read_text()
    # Without --follow, the same run's page does not reload.
    q = subprocess.run([py, REPORT, str(run)], capture_output=True, text=True, timeout=120)
    assert q.returncode == 0, q.stderr
    text = page.read_text()
    assert "http-equiv" not in text and 'src="success_rate.png"' in text


def test_mtq_report_follow_is_report_py_following(spawn, tmp_path):
    matplotlib_python()
    run = tmp_path / "run"
    write_lives(str(run), LIVES)
    page = run / "report" / "index.html"
    p, log = follow(spawn, tmp_path, [sys.executable, MTQ, "report", str(run), "--follow", "1"])
    assert wait_until(lambda: made_from_lives(page), timeout=90), log.read_text()
    os.kill(p.pid, signal.SIGTERM)
    assert p.wait(timeout=60) == 0, log.read_text()
    assert '<meta http-equiv="refresh" content="1">' in page.read_text()


def test_follow_refuses_a_period_of_zero(tmp_path):
    p = subprocess.run([matplotlib_python(), REPORT, str(tmp_path), "--follow", "0"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "--follow: seconds must be > 0" in p.stderr
