"""Nothing unsafe exposed, end to end: the real `streamlit run app.py` (started as test_browser.py
does, so .streamlit/config.toml supplies the address and XSRF setting) in Debian's headless Chromium.
"""

from __future__ import annotations

import http.client
import ipaddress
import pickle
import socket
import uuid
from pathlib import Path
from urllib.parse import urlencode, urlsplit

import pytest
from playwright.sync_api import expect
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from scaling_plane.model import share
from scaling_plane.model.surfaces import Plane
from scaling_plane.ui.frame import WORD_JOINER, provenance_note
from tests.support.browser import SHOTS, no_exception, open_page, wait_idle
from tests.support.hostile import HOSTILE_NAME, HOSTILE_TIERS, Unpickled, hostile_scenario
from tests.support.paths import ROOT

XSRF_COOKIE = "_streamlit_xsrf"
EVIL = "http://evil.example"

# What user text must never become in the page: an image, an element made from an HTML string, a
# javascript: or example.invalid link, or Markdown formatting of its characters (bold, code, struck
# through, maths, an emoji or icon from a shortcode).
INJECTED = r"""() => {
  const found = [];
  const note = (what, el) => found.push(what + ': ' + el.outerHTML.slice(0, 120));
  for (const el of document.querySelectorAll('img')) {
    const src = el.getAttribute('src') || '';
    if (src.includes('example.invalid') || src === 'x' || el.alt === 'x' || el.alt === 'Streamlit logo') note('img', el);
  }
  for (const el of document.querySelectorAll('[onerror], [onload], iframe, script:not([src])')) {
    if (el.tagName !== 'SCRIPT' || el.textContent.includes('alert')) note('element from HTML', el);
  }
  for (const el of document.querySelectorAll('a')) {
    const href = (el.getAttribute('href') || el.getAttribute('xlink:href') || '').trim().toLowerCase();
    if (href.startsWith('javascript') || href.includes('example.invalid')) note('link', el);
  }
  // Markdown that holds user text (the page's own formulas are KaTeX, its alerts have icons)
  const hostile = /onerror|javascript|example\.invalid|smile|red\[|material\/home|big/;
  for (const box of document.querySelectorAll('[data-testid=stMarkdownContainer]')) {
    if (!hostile.test(box.textContent)) continue;
    for (const el of box.querySelectorAll('code, del, s, .katex, b, [data-testid=stIconMaterial]')) note('formatting', el);
    for (const el of box.querySelectorAll('strong, em')) {
      if (['b', 'big', 'it', 'bold', 'x'].includes(el.textContent.trim())) note('formatting', el);
    }
    if (/[\u{1F300}-\u{1FAFF}]/u.test(box.textContent)) note('emoji', box);
  }
  return found;
}"""


def injected(page) -> list[str]:
    return page.evaluate(INJECTED)


def shown(locator) -> str:
    """The text a reader sees (the word joiners that break Streamlit's patterns are invisible)."""
    return locator.inner_text().replace(WORD_JOINER, "")


def watch_dialogs(page) -> list[str]:
    opened: list[str] = []
    page.on("dialog", lambda dialog: (opened.append(dialog.message), dialog.dismiss()))
    return opened


# ------------------------------------------------------------------ user text shown as text

def test_a_link_with_hostile_names_shows_them_as_text(server, page):
    scenario = hostile_scenario()
    query = share.to_query(scenario, "paper")
    assert share.link_fits(query)  # the whole scenario travels in the link, as a shared link would
    dialogs = watch_dialogs(page)
    open_page(page, server, "?" + urlencode(query))

    heading = page.locator("[data-testid=stHeading]").filter(has_text="Headline: scenario")
    expect(heading).to_be_visible()
    assert shown(heading) == f"Headline: scenario {HOSTILE_NAME}"
    caption = page.locator("[data-testid=stCaptionContainer]").filter(has_text="Trace:").first
    assert shown(caption) == provenance_note(scenario)
    sidebar = page.locator("[data-testid=stSidebar]")
    sidebar.locator("[data-testid=stExpander] summary").filter(has_text="Control").click()
    start = sidebar.locator("[data-testid=stSelectbox]").filter(has_text="Start tier")
    expect(start.get_by_role("combobox")).to_have_value(HOSTILE_TIERS[1])  # a select box holds plain text
    assert injected(page) == []
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.set_viewport_size({"width": 1280, "height": 1400})
    page.wait_for_timeout(500)
    page.screenshot(path=str(SHOTS / "security-hostile-names.png"))

    page.locator("[data-testid=stSidebarNav] a").filter(has_text="Policies").click()
    wait_idle(page)
    intro = page.locator("[data-testid=stMarkdownContainer]").filter(has_text="Every policy starts at")
    expect(intro).to_be_visible(timeout=20000)
    assert f"Every policy starts at 2 x {HOSTILE_TIERS[1]}. " in shown(intro)
    explained = page.locator("[data-testid=stMarkdownContainer]").filter(has_text="weighed")
    expect(explained).to_be_visible(timeout=20000)
    assert f"stood at 2 x {HOSTILE_TIERS[1]} and weighed" in shown(explained)
    assert injected(page) == []
    page.screenshot(path=str(SHOTS / "security-hostile-tiers.png"))

    page.locator("[data-testid=stSidebarNav] a").filter(has_text="Surfaces").click()
    wait_idle(page)
    plane = Plane(scenario)
    best, feasible = plane.optima(max(scenario.workload.intensities))
    note = page.locator("[data-testid=stAlert]").filter(has_text="the lowest objective is")
    expect(note).to_be_visible(timeout=20000)
    assert f"the lowest objective is {plane.label(best)}, but" in shown(note)
    assert f"the best feasible configuration is {plane.label(feasible)}." in shown(note)
    assert injected(page) == []
    assert dialogs == []
    no_exception(page)


def test_errors_quoting_hostile_input_show_it_as_text(server, page):
    dialogs = watch_dialogs(page)
    hostile = "<img src=x onerror=alert(1)> [c](javascript:alert(1)) **b** $x$"
    open_page(page, server)
    sidebar = page.locator("[data-testid=stSidebar]")
    sidebar.locator("[data-testid=stExpander] summary").filter(has_text="Node counts").click()
    box = sidebar.get_by_role("textbox", name="Node counts H")
    box.fill(hostile)
    box.press("Enter")
    wait_idle(page)
    error = sidebar.locator("[data-testid=stAlert]").filter(has_text="whole numbers")
    expect(error).to_be_visible(timeout=20000)
    assert f"(got '{hostile}')" in shown(error)
    assert injected(page) == []
    sidebar.locator("[data-testid=stExpander]").filter(has_text="whole numbers").screenshot(path=str(SHOTS / "security-hostile-error.png"))

    # (a page of its own: the link's message, shown once, would shift and so close the sidebar's sections)
    open_page(page, server, "?" + urlencode({"preset": "paper", "sla.[click](javascript:alert(1))": "1"}))
    link = sidebar.locator("[data-testid=stAlert]").filter(has_text="could not be opened")
    expect(link).to_be_visible()
    assert "link parameter 'sla.[click](javascript:alert(1))' is not a scenario field" in shown(link)
    assert injected(page) == []
    assert dialogs == []


# ------------------------------------------------------------------ uploads, through the real server

def files_under(*roots: Path) -> set[Path]:
    return {p for root in roots if root.exists() for p in root.rglob("*") if ".git" not in p.parts and p.is_file()}


def upload_scenario(page, name: str, data: bytes):
    """Load a file with the sidebar's "Load a scenario JSON"; the browser's upload request."""
    chooser = page.locator("[data-testid=stSidebar] [data-testid=stFileUploader] input[type=file]").first
    with page.expect_request(lambda r: "/_stcore/upload_file/" in r.url and r.method == "PUT") as request:
        chooser.set_input_files(files=[{"name": name, "mimeType": "application/json", "buffer": data}])
    wait_idle(page)
    return request.value


def test_an_uploaded_pickle_is_refused_never_unpickled_or_kept(server, page, tmp_path):
    token = uuid.uuid4().hex
    marker = tmp_path / f"unpickled-{token}"
    name = f"[click](javascript:alert(1)) <img src=x onerror=alert(1)> {token[:8]}.json"
    cache = Path.home() / ".streamlit" / "cache"  # where st.cache_data(persist="disk") writes
    before = files_under(ROOT, cache)
    dialogs = watch_dialogs(page)
    open_page(page, server)
    upload_scenario(page, name, pickle.dumps(Unpickled(marker)) + token.encode())

    refusal = page.locator("[data-testid=stSidebar] [data-testid=stAlert]").filter(has_text=token[:8])
    expect(refusal).to_be_visible(timeout=20000)
    assert name in shown(refusal)  # the name, as text; the file refused
    assert not marker.exists(), "the upload was unpickled"
    new = files_under(ROOT, cache) - before
    assert [p for p in new if token[:8] in p.name or token.encode() in p.read_bytes()] == [], "the upload was kept"
    assert not [p for p in new if p.is_relative_to(cache)], "a cache was written to disk"
    assert injected(page) == []
    assert dialogs == []
    expect(page.locator("[data-testid=stHeading]").filter(has_text="Headline: scenario")).to_contain_text("paper")


# ------------------------------------------------------------------ XSRF and CORS on the real server

def request(server: str, method: str, path: str, body: bytes = b"", headers: dict | None = None):
    url = urlsplit(server)
    conn = http.client.HTTPConnection(url.hostname, url.port, timeout=20)
    try:
        conn.request(method, path, body=body, headers=headers or {})
        response = conn.getresponse()
        return response.status, dict(response.getheaders()), response.read()
    finally:
        conn.close()


def xsrf_cookie(server: str) -> str:
    """A fresh XSRF cookie, as the server hands one to every visitor of the page."""
    _, headers, _ = request(server, "GET", "/_stcore/health")  # the page's first request
    cookie = headers.get("set-cookie", "")
    assert cookie.startswith(f"{XSRF_COOKIE}="), headers  # set only while the protection is on
    return cookie.split(";")[0].split("=", 1)[1]


def multipart(data: bytes) -> tuple[bytes, dict]:
    boundary = uuid.uuid4().hex
    body = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"file\"; filename=\"x.json\"\r\n"
            "Content-Type: application/json\r\n\r\n").encode() + data + f"\r\n--{boundary}--\r\n".encode()
    return body, {"Content-Type": f"multipart/form-data; boundary={boundary}"}


def test_the_upload_endpoint_refuses_requests_without_the_xsrf_token(server, page):
    """Streamlit checks the X-Xsrftoken header against the _streamlit_xsrf cookie before anything else
    (web/server/starlette/starlette_routes.py, _check_xsrf). A page on another site can make the
    browser send the cookie, but cannot read it to set the header."""
    open_page(page, server)
    real = upload_scenario(page, "mine.json", b"{}")  # the browser's own upload, to a live session
    path = urlsplit(real.url).path
    token = next((c["value"] for c in page.context.cookies() if c["name"] == XSRF_COOKIE), None)
    assert token, "the page set no XSRF cookie: the protection is off"
    body, headers = multipart(b"{}")

    assert request(server, "PUT", path, body, headers)[0] == 403  # no cookie, no header
    assert request(server, "PUT", path, body, {**headers, "Cookie": f"{XSRF_COOKIE}={token}"})[0] == 403  # cookie only
    other = xsrf_cookie(server)
    assert request(server, "PUT", path, body, {**headers, "Cookie": f"{XSRF_COOKIE}={token}",
                                               "X-Xsrftoken": other})[0] == 403  # another visitor's token
    assert request(server, "DELETE", path, headers={"Cookie": f"{XSRF_COOKIE}={token}"})[0] == 403
    # With the browser's own cookie and header the same request goes through: the 403s are XSRF's.
    assert request(server, "PUT", path, body, {**headers, "Cookie": f"{XSRF_COOKIE}={token}",
                                               "X-Xsrftoken": token})[0] == 204
    fake = path.rsplit("/", 2)[0] + f"/{uuid.uuid4()}/{uuid.uuid4()}"
    assert request(server, "PUT", fake, body, {**headers, "Cookie": f"{XSRF_COOKIE}={other}",
                                               "X-Xsrftoken": other})[0] == 400  # no such session


def test_other_sites_are_not_let_in(server):
    """CORS stays on: no Access-Control-Allow-Origin for a foreign origin, and a websocket
    opened from one is refused (Streamlit compares its Origin with the allowed origins)."""
    _, headers, _ = request(server, "GET", "/_stcore/health", headers={"Origin": EVIL})
    assert "access-control-allow-origin" not in {k.lower() for k in headers}
    _, headers, _ = request(server, "OPTIONS", "/_stcore/upload_file/a/b", headers={
        "Origin": EVIL, "Access-Control-Request-Method": "PUT"})
    assert {k.lower(): v for k, v in headers.items()}.get("access-control-allow-origin") not in (EVIL, "*")

    stream = server.replace("http://", "ws://") + "/_stcore/stream"
    with pytest.raises(InvalidStatus) as refused, connect(stream, origin=EVIL, subprotocols=["streamlit"], open_timeout=20):
        pass
    assert refused.value.response.status_code == 403
    with connect(stream, origin=server, subprotocols=["streamlit"], open_timeout=20) as own:  # its own page may
        assert own.subprotocol == "streamlit"


# ------------------------------------------------------------------ it listens on this machine only

def listening(port: int) -> set[str]:
    """The local addresses with a listening TCP socket on `port`, from /proc/net/tcp and tcp6."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state != "0A" or int(hex_port, 16) != port:  # 0A: LISTEN
                continue
            raw = bytes.fromhex(address)
            # each 32-bit word is in the host's (little-endian) byte order
            packed = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
            found.add(str(ipaddress.ip_address(packed)))
    return found


def own_address() -> str | None:
    """This machine's address on its network, if it has one (no packet is sent)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("203.0.113.1", 9))  # TEST-NET-3: only picks the outgoing interface
        except OSError:
            return None
        address = s.getsockname()[0]
    return None if ipaddress.ip_address(address).is_loopback else address


def test_the_server_listens_on_loopback_only(server):
    port = urlsplit(server).port
    addresses = listening(port)
    assert addresses, f"nothing listens on port {port}"
    assert all(ipaddress.ip_address(a).is_loopback or a == "::ffff:127.0.0.1" for a in addresses), addresses
    network = own_address()
    if network is None:
        pytest.skip("this machine has no network address to try (the /proc check above passed)")
    with pytest.raises(OSError):  # refused: nothing listens there
        socket.create_connection((network, port), timeout=5).close()
