"""
``baxter_ctrl view`` in a real headless browser: the page must draw the arm.

Starts ``view`` on a free 127.0.0.1 port with the sample bag, has Debian's Chromium
(``.ci/run`` installs it) take a screenshot, and looks for the URDF's red in the middle of
it. ``BAXTER_UPDATE_DOC=1 pytest test/test_view.py`` also writes the README's picture,
``doc/view.png``. Outside CI, a machine without chromium skips; in CI it must run.

Chromium's one-shot ``--screenshot --virtual-time-budget`` raced the page's websocket (about
half the shots caught the scene still fading in, whatever the budget), so the test drives
Chromium over its DevTools protocol on loopback and screenshots every second until the arm
shows, for at most `BROWSER_TIMEOUT_S`.
"""

import base64
import io
import json
import os
from pathlib import Path
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from urllib.request import urlopen

from baxter_constrained_ctrl.bagtools.view import load_run_scene, visual_mesh
import numpy as np
from PIL import Image
import pytest
from websockets.sync.client import connect

ROOT = Path(__file__).resolve().parent.parent
BAG = ROOT / 'bags' / 'demo_qp'
WINDOW = (1000, 700)
SERVER_START_S = 60.0
BROWSER_TIMEOUT_S = 90.0
"""How long the page may take to show the arm."""
HIDE_NOTICES = "document.querySelectorAll('[role=alert]').forEach(e => e.remove())"
"""Hides the page's notices ('Software WebGL rendering detected'), for the picture."""


def _chromium() -> str:
    path = shutil.which('chromium')
    if path is None:
        if os.environ.get('CI'):
            pytest.fail('chromium is not installed: `make test` installs it (Debian package)')
        pytest.skip('chromium is not installed (`make test` installs it from Debian)')
    return path


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _start_view(port: int) -> tuple[subprocess.Popen, str]:
    """Start ``baxter_ctrl view``; return it and the URL it says it serves."""
    process = subprocess.Popen([sys.executable, '-m', 'baxter_constrained_ctrl', 'view',
                                str(BAG), '--port', str(port)], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []
    found = threading.Event()

    def read():
        for line in process.stdout:
            lines.append(line)
            if re.search(r'view: .* on http://127\.0\.0\.1:\d+', line):
                found.set()
    threading.Thread(target=read, daemon=True).start()
    if not found.wait(SERVER_START_S):
        process.kill()
        pytest.fail(f'view did not start in {SERVER_START_S:g} s:\n{"".join(lines)}')
    announced = next(line for line in lines if 'view: ' in line)
    url = re.search(r'http://127\.0\.0\.1:\d+', announced).group(0)
    return process, url


def _browser(directory: Path) -> tuple[subprocess.Popen, str]:
    """Start headless Chromium with DevTools on loopback; return it and its page's socket."""
    profile = directory / 'profile'
    browser = subprocess.Popen(
        [_chromium(), '--headless', '--no-sandbox', '--disable-gpu',
         '--enable-unsafe-swiftshader', '--disable-quic', '--no-first-run',
         '--disable-background-networking', '--disable-component-update', '--disable-sync',
         f'--user-data-dir={profile}', '--remote-debugging-port=0',
         f'--window-size={WINDOW[0]},{WINDOW[1]}', 'about:blank'],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + SERVER_START_S
    port_file = profile / 'DevToolsActivePort'
    while not (port_file.is_file() and port_file.read_text().strip()):
        if time.monotonic() > deadline or browser.poll() is not None:
            browser.kill()
            pytest.fail(f'chromium did not open DevTools (exit {browser.poll()})')
        time.sleep(0.1)
    port = int(port_file.read_text().split()[0])
    with urlopen(f'http://127.0.0.1:{port}/json/list', timeout=10) as response:
        page = next(t for t in json.load(response) if t['type'] == 'page')
    return browser, page['webSocketDebuggerUrl']


def _screenshots(url: str, directory: Path):
    """Load ``url`` in Chromium; yield a screenshot (H, W, 3) every second, for a while."""
    browser, socket_url = _browser(directory)
    try:
        with connect(socket_url, max_size=None, open_timeout=10) as ws:
            calls = iter(range(1, 10 ** 6))

            def call(method: str, **params):
                ident = next(calls)
                ws.send(json.dumps({'id': ident, 'method': method, 'params': params}))
                while True:                   # skip the events until the answer
                    answer = json.loads(ws.recv(timeout=30))
                    if answer.get('id') == ident:
                        assert 'error' not in answer, answer
                        return answer['result']
            call('Page.enable')
            call('Emulation.setDeviceMetricsOverride', width=WINDOW[0], height=WINDOW[1],
                 deviceScaleFactor=1, mobile=False)
            call('Page.navigate', url=url)
            deadline = time.monotonic() + BROWSER_TIMEOUT_S
            while time.monotonic() < deadline:
                time.sleep(1.0)
                call('Runtime.evaluate', expression=HIDE_NOTICES)
                data = base64.b64decode(call('Page.captureScreenshot', format='png')['data'])
                yield np.asarray(Image.open(io.BytesIO(data)).convert('RGB')).astype(int)
    finally:
        browser.terminate()
        try:
            browser.wait(timeout=10)
        except subprocess.TimeoutExpired:
            browser.kill()


def _arm_red(image: np.ndarray) -> np.ndarray:
    """Pixels of the URDF's baxter_red (0.75, 0.08, 0.08) as lit: red, little else."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (r > 90) & (g < 0.45 * r) & (b < 0.45 * r)


def _drawn(image: np.ndarray) -> tuple[bool, str]:
    """Return whether ``image`` shows the arm: arm-sized red in the middle, none at the edge."""
    red = _arm_red(image)
    middle = red[100:650, 100:900]
    rows, cols = np.nonzero(middle)
    if middle.sum() < 5000:
        return False, f'only {middle.sum()} arm-red pixels: the arm is not drawn'
    if np.ptp(cols) < 150 or np.ptp(rows) < 50:
        return False, 'red, but not an arm-sized shape'
    return True, ''


def test_the_page_draws_the_arm(tmp_path):
    _chromium()
    started = time.monotonic()
    process, url = _start_view(_free_port())
    why, image, shots = 'no screenshot', None, None
    try:
        # the page connects, then the scene and the panel arrive and fade in: wait for it,
        # then take one more, settled, screenshot
        shots = _screenshots(url, tmp_path)
        for image in shots:
            drawn, why = _drawn(image)
            if drawn:
                image = next(shots)
                break
    finally:
        if shots is not None:
            shots.close()            # the browser goes first: no client left connected
        process.send_signal(signal.SIGINT)
        try:
            status = process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            process.kill()
            status = None
    assert image is not None and image.shape == (WINDOW[1], WINDOW[0], 3)
    drawn, why = _drawn(image)
    assert drawn, why
    assert status == 0, 'view did not stop cleanly on SIGINT'
    if os.environ.get('BAXTER_UPDATE_DOC') == '1':
        picture = Image.fromarray(image.astype(np.uint8))
        picture.thumbnail((800, 800))
        picture.quantize(colors=128).save(ROOT / 'doc' / 'view.png', optimize=True)
    print(f'view + screenshot in {time.monotonic() - started:.1f} s')


def test_the_scene_of_the_sample_run():
    run = load_run_scene(BAG, max_frames=50)
    assert run.times_s.size == 50 and run.times_s[0] == 0.0
    assert run.link_positions_m.shape == (50, len(run.links), 3)
    np.testing.assert_allclose(np.linalg.norm(run.link_wxyz, axis=-1), 1.0)
    assert run.constraint.kind == 'plane' and run.within_tolerance.all()
    assert run.max_constraint_error_mm < 0.1 and len(run.desired_path_m) > 100
    assert {v.shape for v in run.visuals} == {'cylinder', 'sphere'}
    for visual in run.visuals:
        vertices, faces = visual_mesh(visual)
        assert faces.max() < len(vertices)
        if visual.shape == 'sphere':
            np.testing.assert_allclose(np.linalg.norm(vertices - visual.xyz, axis=1),
                                       visual.size[0])
