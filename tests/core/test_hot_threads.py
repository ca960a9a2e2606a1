"""The spinning-thread check every test file ends with (tests/conftest.py) can fail."""

from __future__ import annotations

import threading
import time

from tests.hot_threads import hot_threads


def test_a_spinning_thread_is_named_and_an_idle_one_is_not():
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            pass

    def idle() -> None:
        stop.wait()

    threads = [threading.Thread(target=f, name=n) for f, n in ((spin, "spinner"), (idle, "idler"))]
    for t in threads:
        t.start()
    try:
        time.sleep(0.05)
        hot = hot_threads(window_s=0.5, share=0.2)
    finally:
        stop.set()
        for t in threads:
            t.join()
    assert len(hot) == 1 and hot[0].startswith("spinner (tid "), hot
