"""Headless Debian Chromium driven by Selenium (Debian chromedriver): the monitor page as
a person sees it.  No download: /usr/bin/chromium and /usr/bin/chromedriver (apt, make
setup); a fresh --user-data-dir per browser."""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         # background tabs keep their timers (the operator's heartbeat) at full rate
         "--disable-background-timer-throttling", "--disable-renderer-backgrounding",
         "--disable-backgrounding-occluded-windows", "--window-size=1500,1250"]


def available() -> str | None:
    """None when the browser can be driven, else why not."""
    for p in (CHROMIUM, CHROMEDRIVER):
        if not Path(p).exists():
            return f"{p} not installed (make setup: apt chromium chromium-driver)"
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium not installed (make setup)"
    return None


class Browser:
    def __init__(self):
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        self.profile = tempfile.mkdtemp(prefix="rths-chromium-")
        o = webdriver.ChromeOptions()
        o.binary_location = CHROMIUM
        for f in FLAGS + [f"--user-data-dir={self.profile}"]:
            o.add_argument(f)
        self.d = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=o)
        self.d.set_page_load_timeout(30)
        self.tabs = {}

    def open(self, name: str, url: str):
        """Open url in a tab of its own called name (the first tab is reused)."""
        if self.tabs:
            self.d.switch_to.new_window("tab")
        self.d.get(url)
        self.tabs[name] = self.d.current_window_handle
        return self

    def tab(self, name: str):
        self.d.switch_to.window(self.tabs[name])
        return self.d

    def js(self, name: str, script: str):
        return self.tab(name).execute_script(script)

    def buttons(self, name: str) -> list:
        from selenium.webdriver.common.by import By
        return [b.text for b in self.tab(name).find_elements(By.CSS_SELECTOR, "button.cmd") if b.is_displayed()]

    def click(self, name: str, element_id: str) -> None:
        from selenium.webdriver.common.by import By
        self.tab(name).find_element(By.ID, element_id).click()

    def shot(self, name: str, path) -> Path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        self.tab(name).save_screenshot(str(path))
        return Path(path)

    def close(self):
        try:
            self.d.quit()
        finally:
            shutil.rmtree(self.profile, ignore_errors=True)
