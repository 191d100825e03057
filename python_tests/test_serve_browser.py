"""`placer serve` in a real browser (headless Chromium through WebDriver):
the page loads, a scene and a category are picked, the suggestion is drawn
as the API answers it, a rectangle is drawn as an annotation and saved, and
the saved mask is checked cell by cell against the rectangle; then the
annotation's best program is fitted, and one piece is furnished and undone.

Screenshots go to $PLACER_SCREENSHOTS when it is set (the README's picture
is made so), else into the test's temporary folder.

Needs /usr/bin/chromium and /usr/bin/chromedriver (Debian's chromium and
chromium-driver): scripts/test.sh installs them."""

from __future__ import annotations

import json
import os
import subprocess
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select, WebDriverWait

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")


@pytest.fixture
def server(placer, tmp_path):
    annotations = tmp_path / "annotations"
    p = subprocess.Popen(
        [str(placer), "serve", "--port", "0", "--annotations", str(annotations)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        line = p.stdout.readline()
        assert line.startswith("placer serve: http://127.0.0.1:"), line + p.stderr.read()
        yield line.split()[-1], annotations
    finally:
        p.kill()
        p.wait()


@pytest.fixture
def browser():
    assert CHROMIUM.exists() and CHROMEDRIVER.exists(), "install Debian's chromium and chromium-driver"
    # The drivers are given: Selenium has nothing to look up or report.
    os.environ.setdefault("SE_AVOID_STATS", "true")
    o = Options()
    o.binary_location = str(CHROMIUM)
    # Without the background-networking flags Chromium keeps calling out,
    # and this machine's closed network refuses it.
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
              "--disable-background-networking", "--disable-component-update", "--disable-sync",
              "--window-size=1500,950"]:
        o.add_argument(a)
    d = webdriver.Chrome(options=o, service=Service(str(CHROMEDRIVER)))
    try:
        yield d
    finally:
        d.quit()


def settle(d, timeout=60):
    """Waits until the page is idle (no request in flight)."""
    WebDriverWait(d, timeout).until(lambda d: d.execute_script(
        "return document.body.dataset.state === 'ready'"))


def post(url: str, path: str, body: dict) -> dict:
    req = urllib.request.Request(url.rstrip("/") + path, data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read())


def cell_centre_offset(d, canvas, grid, i, j):
    """The pointer offset from the canvas's centre (WebDriver's origin) of
    cell (i, j)'s centre, by the page's view (its data attributes) and the
    spec's grid: row 0 is the southmost."""
    v = {k: float(canvas.get_attribute(f"data-{k}")) for k in ("scale", "xmin", "ymax", "margin")}
    x = grid["xmin"] + (j + 0.5) * grid["resolution"]
    y = grid["ymin"] + (i + 0.5) * grid["resolution"]
    px = v["margin"] + (x - v["xmin"]) * v["scale"]
    py = v["margin"] + (v["ymax"] - y) * v["scale"]
    w, h = canvas.size["width"], canvas.size["height"]
    return round(px - w / 2), round(py - h / 2)


def shoot(d, tmp_path, name):
    folder = Path(os.environ.get("PLACER_SCREENSHOTS", tmp_path))
    folder.mkdir(parents=True, exist_ok=True)
    d.save_screenshot(str(folder / name))


def test_the_page_suggests_annotates_saves_and_furnishes(server, browser, tmp_path, placer):
    url, annotations = server
    d = browser
    d.get(url)
    settle(d)
    scenes = Select(d.find_element(By.ID, "scene-list"))
    assert len(scenes.options) > 10
    # From the seventh room on, the first where a nightstand has a place
    # (a bed with a nightstand on each side leaves none for a third).
    for index in range(6, len(scenes.options)):
        scenes.select_by_index(index)
        settle(d)
        Select(d.find_element(By.ID, "category")).select_by_value("nightstand")
        settle(d)
        # The drawn suggestion is the API's answer for the same scene and object.
        scene = d.execute_script("return window.placer.state.scene")
        size = [float(d.find_element(By.ID, "width").get_attribute("value")),
                float(d.find_element(By.ID, "depth").get_attribute("value"))]
        answer = post(url, "/api/suggest", {"scene": scene, "object": "nightstand", "size": size})
        if answer["total"] > 0:
            break
    assert answer["total"] > 0
    assert d.find_element(By.ID, "program").get_attribute("value") == answer["program"]
    assert int(d.execute_script("return document.body.dataset.maskCells")) == answer["total"]
    tinted = d.execute_script("""
        const c = document.getElementById('mask');
        const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0; for (let p = 3; p < px.length; p += 4) if (px[p] > 0) n++;
        return n;""")
    assert tinted > answer["total"], "the mask layer is drawn"
    shoot(d, tmp_path, "serve-suggest.png")

    # Annotate: a rectangle of south-facing cells, dragged corner to corner.
    d.find_element(By.CSS_SELECTOR, 'input[name="mode"][value="annotate"]').click()
    Select(d.find_element(By.ID, "annot-k")).select_by_value("2")
    grid = answer["grid"]
    h, w = grid["height"], grid["width"]
    (i0, j0), (i1, j1) = (h // 3, w // 4), (h // 2, w // 2)
    canvas = d.find_element(By.ID, "pointer")
    a = cell_centre_offset(d, canvas, grid, i0, j0)
    b = cell_centre_offset(d, canvas, grid, i1, j1)
    ActionChains(d).move_to_element_with_offset(canvas, *a).click_and_hold() \
        .move_to_element_with_offset(canvas, *b).release().perform()
    assert "S %d" % ((i1 - i0 + 1) * (j1 - j0 + 1)) in d.find_element(By.ID, "annot-info").text
    d.find_element(By.ID, "annot-id").send_keys("drawn-1")
    d.find_element(By.ID, "annot-save").click()
    WebDriverWait(d, 30).until(lambda d: d.execute_script("return document.body.dataset.saved"))
    settle(d)
    shoot(d, tmp_path, "serve-annotate.png")

    saved = np.load(annotations / "drawn-1.npy")
    expected = np.zeros((4, h, w), dtype=saved.dtype)
    expected[2, i0:i1 + 1, j0:j1 + 1] = 1
    assert saved.shape == expected.shape
    assert np.array_equal(saved, expected), np.argwhere(saved != expected)[:5]
    pair = json.loads((annotations / "drawn-1.json").read_text())
    assert pair["format"] == "placer-pair/1" and pair["query"]["category"] == "nightstand"
    assert pair["scene"]["id"] == scene["id"]
    ev = subprocess.run([str(placer), "eval", "--pairs", str(annotations), "--predictor", "free", "--json"],
                        capture_output=True, text=True)
    assert ev.returncode == 0, ev.stderr

    # Fit: the best program of the DSL for what was drawn, with its F1.
    d.find_element(By.ID, "annot-fit").click()
    WebDriverWait(d, 60).until(lambda d: "F1" in d.find_element(By.ID, "annot-info").text
                               or "no leaf" in d.find_element(By.ID, "annot-info").text)
    settle(d)

    # Furnish: click an allowed cell, then undo.
    d.find_element(By.CSS_SELECTOR, 'input[name="mode"][value="furnish"]').click()
    d.find_element(By.ID, "auto-next").click()  # off: one step only
    d.find_element(By.ID, "suggest").click()
    settle(d)
    before = d.execute_script("return window.placer.state.scene.objects.length")
    cell = d.execute_script("""
        const s = window.placer.state, g = s.maskGrid;
        for (let k = 0; k < 4; k++) for (let i = 0; i < g.height; i++) for (let j = 0; j < g.width; j++)
            if (s.mask[(k * g.height + i) * g.width + j]) return [i, j];
        return null;""")
    assert cell is not None
    ActionChains(d).move_to_element_with_offset(canvas, *cell_centre_offset(d, canvas, grid, *cell)) \
        .click().perform()
    settle(d)
    after = d.execute_script("return window.placer.state.scene")
    assert len(after["objects"]) == before + 1
    assert after["objects"][-1]["category"] == "nightstand"
    shoot(d, tmp_path, "serve-furnish.png")
    d.find_element(By.ID, "undo").click()
    settle(d)
    assert d.execute_script("return window.placer.state.scene.objects.length") == before
    errors = [e for e in d.get_log("browser") if e["level"] == "SEVERE" and "favicon" not in e["message"]]
    assert not errors, errors
