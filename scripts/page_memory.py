#!/usr/bin/env python3
# Usage: python3 scripts/page_memory.py target/release/grasp-synth 18181
# 20 stored 6.6 MB examples (a 190,000-point contour), then four concurrent GET ?limit=1000; RSS of the server before,
# at the peak and after.
import json, math, subprocess, sys, threading, time, urllib.request, os
binary, port = sys.argv[1], sys.argv[2]
import tempfile
db = os.path.join(tempfile.mkdtemp(), "page-memory.db")
for s in ("", "-wal", "-shm"):
    try: os.remove(db + s)
    except FileNotFoundError: pass
srv = subprocess.Popen([binary, "serve", "--bind", f"127.0.0.1:{port}", "--database", db, "--request-timeout", "600"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
base = f"http://127.0.0.1:{port}"
def req(method, path, body=None):
    data = None if body is None else (body if isinstance(body, bytes) else json.dumps(body).encode())
    r = urllib.request.Request(base + path, data=data, method=method, headers={"content-type": "application/json"})
    with urllib.request.urlopen(r, timeout=600) as f:
        return f.status, f.read()
for _ in range(100):
    try:
        req("GET", "/healthz"); break
    except Exception: time.sleep(0.2)
def rss():
    with open(f"/proc/{srv.pid}/status") as f:
        for l in f:
            if l.startswith("VmRSS"): return int(l.split()[1]) // 1024
req("POST", "/v1/hands", {"name": "jaw", "plugin": "parallel_jaw", "params": {"max_aperture": 0.08}})
n = 190000
contour = [[round(0.03 * math.cos(2 * math.pi * k / n), 12), round(0.03 * math.sin(2 * math.pi * k / n), 12)] for k in range(n)]
body = json.dumps({"object": {"contour": contour}, "contacts": [0, n // 2]}).encode()
print("example bytes", len(body))
t = time.time()
for i in range(20):
    req("POST", "/v1/hands/jaw/examples", body)
print("stored 20 in %.0f s" % (time.time() - t))
before = rss()
peak = [before]
stop = False
def watch():
    while not stop:
        peak[0] = max(peak[0], rss()); time.sleep(0.02)
w = threading.Thread(target=watch); w.start()
sizes = []
def get():
    s, b = req("GET", "/v1/hands/jaw/examples?limit=1000"); sizes.append(len(b))
ts = [threading.Thread(target=get) for _ in range(4)]
[t.start() for t in ts]; [t.join() for t in ts]
time.sleep(1); stop = True; w.join()
print("answer bytes", sizes, "examples per page", [len(json.loads(req("GET", "/v1/hands/jaw/examples?limit=1000")[1])["examples"])])
print("RSS MB before", before, "peak", peak[0], "after", rss())
srv.terminate()
