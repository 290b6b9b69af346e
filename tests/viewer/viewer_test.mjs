// The viewer page in a real browser (Debian's chromium, driven by playwright-core): a stream
// written by the library (viewer_stream, the C API) and served by the documented one-line
// command; the page shows the newest frame, the slider and the arrow keys move through the
// frames, frames appended while the page is open appear, a broken manifest line is reported
// while the other frames play, the views of an orbit switch by button and by dragging, and a
// step rendered again reloads its frame only, the page staying on its step and view, playing on;
// a 100,000-frame manifest shows, costs a 304 while unchanged and is split only where it grew.
// Screenshots go to OUT. Usage:
//   node viewer_test.mjs --modules NODE_MODULES_PARENT --stream VIEWER_STREAM --out OUT
//                        [--python python3] [--chromium /usr/bin/chromium]
import { spawn, execFileSync } from "node:child_process";
import { createRequire } from "node:module";
import fs from "node:fs";
import http from "node:http";
import path from "node:path";

const args = Object.fromEntries(
  process.argv.slice(2).reduce((pairs, a, i, all) => (a.startsWith("--") ? [...pairs, [a.slice(2), all[i + 1]]] : pairs), []));
const require = createRequire(path.join(path.resolve(args.modules), "package.json"));
const { chromium } = require("playwright-core");
const out = path.resolve(args.out);
const site = path.join(out, "site");
const python = args.python || "python3";
let failures = 0;

function check(ok, what) {
  console.log((ok ? "ok   " : "FAIL ") + what);
  if (!ok) failures++;
}

function writeStream(first, last, dir = site, views = ["views", "orbit", "6"]) {
  execFileSync(args.stream, [dir, String(first), String(last), ...views], { stdio: "inherit" });
}

// The same while the test goes on reading the server's log (execFileSync would hold its lines
// back until the program is done, and they would seem to come after what it wrote).
function writeStreamLive(first, last, dir = site, views = ["views", "orbit", "6"]) {
  return new Promise((resolve, reject) => {
    const p = spawn(args.stream, [dir, String(first), String(last), ...views], { stdio: "inherit" });
    p.on("error", reject);
    p.on("exit", (code) => (code === 0 ? resolve() : reject(new Error("viewer_stream exited with " + code))));
  });
}

// GET with the path sent exactly as written (no normalisation by the client).
function rawGet(port, rawPath) {
  return new Promise((resolve, reject) => {
    const req = http.request({ host: "127.0.0.1", port, path: rawPath, method: "GET" }, (res) => {
      let body = "";
      res.on("data", (d) => (body += d));
      res.on("end", () => resolve({ status: res.statusCode, body }));
    });
    req.on("error", reject);
    req.end();
  });
}

// The server's request log, one line a request: "GET /melt.jsonl HTTP/1.1" 200 -.
let requests = "";
const requested = (file) => requests.split("\n").filter((l) => l.includes(`"GET /${file} `));

// Resolves once the page has read the manifest FILE twice more and taken in what it read: the
// first new request may have been answered before whatever the test just wrote, the second was
// sent after it, and the third once the page had taken in the second.
async function pollsAfter(file, timeout = 15000) {
  const start = requested(file).length, t0 = Date.now();
  while (requested(file).length < start + 3) {
    if (Date.now() - t0 > timeout) throw new Error("the page stopped reading " + file);
    await new Promise((r) => setTimeout(r, 50));
  }
}

// The documented command: python3 -m http.server --bind 127.0.0.1 --directory DIR (port 0
// picks a free port; the server prints the one it took).
function serve() {
  const server = spawn(python, ["-u", "-m", "http.server", "0", "--bind", "127.0.0.1", "--directory", site],
                       { stdio: ["ignore", "pipe", "pipe"] });
  return new Promise((resolve, reject) => {
    let seen = "";
    const timer = setTimeout(() => reject(new Error("http.server did not start: " + seen)), 10000);
    server.stdout.on("data", (d) => {
      seen += d;
      const m = /port (\d+)/.exec(seen);
      if (m) { clearTimeout(timer); resolve({ server, port: Number(m[1]) }); }
    });
    server.stderr.on("data", (d) => (requests += d));  // request log
    server.on("exit", (code) => reject(new Error("http.server exited with " + code + ": " + seen)));
  });
}

async function main() {
  fs.rmSync(out, { recursive: true, force: true });
  fs.mkdirSync(site, { recursive: true });
  fs.writeFileSync(path.join(out, "secret.txt"), "outside the served directory");
  writeStream(0, 4);
  writeStream(0, 2, path.join(site, "plain"), []);  // one camera, no `views`
  // A second stream in the same directory: its own manifest, pe.jsonl.
  const pe = ["output", path.join(site, "pe.*.png"), "view", "0", "0"];
  writeStream(0, 3, site, pe);
  check(fs.readFileSync(path.join(site, "streams.txt"), "utf8") === "melt.jsonl\npe.jsonl\n",
        "streams.txt lists both manifests");
  check(fs.existsSync(path.join(site, "viewer.html")), "the library wrote viewer.html next to the frames");

  const { server, port } = await serve();
  // A new, empty profile (playwright passes it as --user-data-dir).
  const browser = await chromium.launchPersistentContext(fs.mkdtempSync(path.join(out, "profile-")), {
    executablePath: args.chromium || "/usr/bin/chromium",
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync"],
    viewport: { width: 900, height: 700 },
  });
  try {
    // The server keeps to its directory: '..' in any spelling does not leave it.
    for (const p of ["/../secret.txt", "/%2e%2e/secret.txt", "/..%2fsecret.txt", "/a/../../secret.txt"]) {
      const r = await rawGet(port, p);
      check(r.status === 404 && !r.body.includes("outside the served"), "GET " + p + " -> " + r.status);
    }

    const page = await browser.newPage();
    const pageErrors = [];
    page.on("pageerror", (e) => pageErrors.push(e.message));
    await page.goto(`http://127.0.0.1:${port}/viewer.html?poll=200`);
    const body = page.locator("body");
    const frame = page.locator("#frame");
    // The frame's file (its address without the ?v= of its manifest line).
    const shownFile = async () => (await frame.getAttribute("src")).split("?")[0];
    const shot = (name) => page.screenshot({ path: path.join(out, name + ".png") });
    const loaded = (on = page) => on.waitForFunction(() => {
      const img = document.getElementById("frame");
      return img.complete && img.naturalWidth > 0 && img.getAttribute("src").split("?")[0] ===
        encodeURIComponent(document.getElementById("info").textContent.split(/\s+/).pop());
    });

    // The newest frame, in the first view.
    await page.waitForSelector("body[data-frames='5']");
    await loaded();
    check(await body.getAttribute("data-step") === "4", "the newest frame (step 4) shows first");
    check((await shownFile()) === "melt.orbit00.000000004.png", "the first view's file");
    check((await frame.evaluate((img) => img.naturalWidth)) === 320, "the frame image decoded (320 px wide)");
    check((await page.locator("#times").textContent()).includes("volume"), "stage timings are shown");
    check((await page.locator("#views button").count()) === 6, "one button per view of the orbit");
    await shot("1-newest");
    const newest = await frame.screenshot();

    // The slider and the arrow keys move through the frames.
    await page.locator("#slider").fill("1");
    await page.waitForSelector("body[data-step='1']");
    check(true, "the slider moves to step 1");
    await loaded();
    check(!(await frame.screenshot()).equals(newest), "step 1 looks different from step 4");
    await shot("2-slider-step1");
    await page.locator("#stage").click();
    await page.keyboard.press("ArrowLeft");
    await page.waitForSelector("body[data-step='0']");
    await page.keyboard.press("ArrowRight");
    await page.keyboard.press("ArrowRight");
    await page.waitForSelector("body[data-step='2']");
    check(await page.locator("#slider").inputValue() === "2", "arrow keys step and the slider follows");

    // Views: a button, then a drag sideways through the orbit.
    await page.locator("#views button", { hasText: "orbit02" }).click();
    await page.waitForSelector("body[data-view='orbit02']");
    await loaded();
    check((await shownFile()) === "melt.orbit02.000000002.png", "the view button shows that view's file");
    const orbit02 = await frame.screenshot();
    await shot("3-view-orbit02");
    const boxOf = await frame.boundingBox();
    const y = boxOf.y + boxOf.height / 2;
    await page.mouse.move(boxOf.x + boxOf.width * 0.2, y);
    await page.mouse.down();
    // One sixth of the picture's width turns one view of six: two sixths to the left, two on.
    await page.mouse.move(boxOf.x + boxOf.width * 0.2 - boxOf.width / 3, y, { steps: 8 });
    await page.mouse.move(boxOf.x + boxOf.width * 0.2 - boxOf.width / 3 - 1, y);
    await page.mouse.up();
    await page.waitForSelector("body[data-view='orbit04']");
    await loaded();
    check(!(await frame.screenshot()).equals(orbit02), "dragging turned to orbit04, a different picture");
    await shot("4-dragged-orbit04");

    // Frames appended while the page is open, after a broken manifest line: the newest is
    // followed, the broken line is reported, and every good frame still plays.
    await page.keyboard.press("End");
    await page.waitForSelector("body[data-step='4']");
    fs.appendFileSync(path.join(site, "melt.jsonl"), '{"step": 5, "file": broken\n');
    writeStream(5, 6);
    // (A poll may catch step 6 before its view orbit04 is written; the page then shows another
    // view of step 6 until orbit04 comes.)
    await page.waitForSelector("body[data-step='6'][data-view='orbit04']", { timeout: 15000 });
    await loaded();
    check(await body.getAttribute("data-frames") === "7", "appended steps 5 and 6 appeared (7 steps), in the chosen view");
    const errors = await page.locator("#errors").textContent();
    check(/melt\.jsonl line 31: not JSON/.test(errors), "the broken line is reported on the page: " +
          JSON.stringify(errors.split("\n")[1] || errors));
    // Many broken lines: all counted, the first 100 said (a list of every one once grew without
    // bound, joined again at every poll).
    fs.appendFileSync(path.join(site, "melt.jsonl"), '{"step": 7, "file": broken\n'.repeat(300));
    await page.waitForFunction(() => /^301 manifest lines skipped/.test(document.querySelector("#errors").textContent));
    const many = await page.locator("#errors").textContent();
    check(many.split("\n").length === 101 && /the first 100 of the messages/.test(many),
          "301 broken lines are counted and 100 of them said: " + JSON.stringify(many.split("\n")[0]));
    await shot("5-appended-and-broken-line");

    // Play from the first frame at 20 frames/s: it runs through to the newest and stops there.
    await page.keyboard.press("Home");
    await page.waitForSelector("body[data-step='0']");
    await page.locator("#rate").fill("20");
    await page.locator("#play").click();
    await page.waitForSelector("body[data-step='6']", { timeout: 15000 });
    check(true, "playing runs through every good frame to the newest");
    await page.locator("#play").click();
    await shot("6-played-to-end");

    // A step rendered again rewrites the manifest (a restart that repeats steps, `run 0` twice):
    // the page stays on its step and view, and loads again only the frame that was replaced (a
    // rewrite once put the page on the newest frame and loaded every frame afresh).
    await page.locator("#slider").fill("3");
    await page.waitForSelector("body[data-step='3']");
    const step3 = await frame.getAttribute("src");
    await page.locator("#slider").fill("1");
    await page.waitForSelector("body[data-step='1']");
    await loaded();
    const step1 = await frame.getAttribute("src");
    await page.locator("#follow").uncheck();
    await writeStreamLive(3, 3);
    await pollsAfter("melt.jsonl");
    check(await body.getAttribute("data-step") === "1" && await body.getAttribute("data-view") === "orbit04",
          "a rewritten manifest leaves the page on its step and view (1, orbit04): " +
          await body.getAttribute("data-step") + ", " + await body.getAttribute("data-view"));
    check(await frame.getAttribute("src") === step1, "the frame shown, not rendered again, is not loaded again");
    await page.locator("#slider").fill("3");
    await page.waitForSelector("body[data-step='3']");
    await loaded();
    check(await frame.getAttribute("src") !== step3, "the step rendered again is loaded afresh");
    // Playing through a rewrite: it goes on from where it was (2 s a frame, so that the rewrite
    // comes long before the newest frame).
    await page.keyboard.press("Home");
    await page.waitForSelector("body[data-step='0']");
    await page.locator("#rate").fill("0.5");
    await page.locator("#play").click();
    await writeStreamLive(5, 5);
    await pollsAfter("melt.jsonl");
    const playedTo = Number(await body.getAttribute("data-step"));
    check(playedTo < 6, "a rewrite while playing does not jump to the newest frame (at step " + playedTo + ")");
    let goesOn = true;
    try {
      await page.waitForSelector(`body[data-step='${playedTo + 1}']`, { timeout: 10000 });
    } catch (e) { goesOn = false; }
    check(goesOn && (await page.locator("#play").textContent()) === "pause", "and playing goes on to the next step");
    await page.locator("#play").click();
    await page.locator("#follow").check();

    // The other stream of the directory, chosen on the page: its frames, no view buttons.
    check(await page.locator("#streams").isVisible(), "a stream choice with two streams");
    await page.locator("#stream").selectOption("pe.jsonl");
    await page.waitForSelector("body[data-stream='pe.jsonl'][data-frames='4']");
    await loaded();
    check((await shownFile()) === "pe.000000003.png", "the chosen stream's newest frame");
    check((await page.locator("#views button").count()) === 0, "the pe stream has no view buttons");
    check(new URL(page.url()).searchParams.get("stream") === "pe.jsonl", "the address names the stream");
    const before = await frame.screenshot(), beforeSrc = await frame.getAttribute("src");
    await shot("7-second-stream");
    // Step 3 rendered again (another picture): its line is replaced, not added, and the page
    // shows the new file.
    writeStream(3, 3, site, [...pe, "background", "white"]);
    check(fs.readFileSync(path.join(site, "pe.jsonl"), "utf8").trim().split("\n").length === 4,
          "the step rendered again replaced its manifest line");
    await page.waitForFunction((src) => document.getElementById("frame").getAttribute("src") !== src, beforeSrc);
    await loaded();
    check(await body.getAttribute("data-frames") === "4", "still four steps on the page");
    check(!(await frame.screenshot()).equals(before), "the replaced frame shows its new picture");
    await shot("8-replaced-step");
    // The first stream again, by the address.
    await page.goto(`http://127.0.0.1:${port}/viewer.html?poll=200&stream=melt.jsonl`);
    await page.waitForSelector("body[data-stream='melt.jsonl'][data-frames='7']");
    check(true, "?stream= picks the stream");

    // A stream without `views`: no view buttons, the newest frame shows.
    await page.goto(`http://127.0.0.1:${port}/plain/viewer.html?poll=200`);
    await page.waitForSelector("body[data-frames='3']");
    await loaded();
    check(await body.getAttribute("data-step") === "2" && (await shownFile()) === "melt.000000002.png",
          "a stream without views shows its newest frame");
    check((await page.locator("#views button").count()) === 0, "and no view buttons");
    await shot("9-plain-stream");
    check(pageErrors.length === 0, "no script errors on the page " + JSON.stringify(pageErrors));

    // A long run's manifest: 100,000 frames (`views orbit 12` over 8,334 steps; 40 MB). The page
    // shows the newest frame and the first within a generous bound; while the manifest stays as
    // it is, each read is answered 304 (no body); lines appended are taken in without splitting
    // the whole manifest again (it once downloaded and split all of it every second).
    const big = path.join(site, "big"), bigManifest = path.join(big, "big.jsonl");
    fs.mkdirSync(big);
    fs.copyFileSync(path.join(site, "viewer.html"), path.join(big, "viewer.html"));
    fs.writeFileSync(path.join(big, "streams.txt"), "big.jsonl\n");
    ["first", "middle", "newest"].forEach((name, k) =>
      fs.copyFileSync(path.join(site, "plain", `melt.00000000${k}.png`), path.join(big, name + ".png")));
    const template = JSON.parse(fs.readFileSync(path.join(site, "plain", "melt.jsonl"), "utf8").split("\n")[0]);
    const bigLine = (k, file) => JSON.stringify({ ...template, step: k, time: 0.005 * k, file }) + "\n";
    const count = 100000;
    fs.writeFileSync(bigManifest, Array.from({ length: count }, (_, k) =>
      bigLine(k, k === 0 ? "first.png" : k === count - 1 ? "newest.png" : "middle.png")).join(""));
    // Written a minute ago (the page trusts a Last-Modified only once it is 2 s old).
    const minuteAgo = new Date(Date.now() - 60000);
    fs.utimesSync(bigManifest, minuteAgo, minuteAgo);
    const bigPage = await browser.newPage();
    bigPage.on("pageerror", (e) => pageErrors.push(e.message));
    // Every string the page splits, by length (the manifest is read line by line with split).
    await bigPage.addInitScript(() => {
      const split = String.prototype.split;
      window.splitLengths = [];
      String.prototype.split = function (...a) { window.splitLengths.push(this.length); return split.apply(this, a); };
    });
    const t0 = Date.now();
    await bigPage.goto(`http://127.0.0.1:${port}/big/viewer.html?poll=200`);
    await bigPage.waitForSelector(`body[data-frames='${count}'][data-step='${count - 1}']`, { timeout: 60000 });
    await loaded(bigPage);
    const tNewest = (Date.now() - t0) / 1000;
    check(tNewest < 30, `the newest of ${count} frames shows (after ${tNewest.toFixed(1)} s)`);
    const t1 = Date.now();
    await bigPage.keyboard.press("Home");
    await bigPage.waitForSelector("body[data-step='0']");
    await loaded(bigPage);
    const tFirst = (Date.now() - t1) / 1000;
    check(tFirst < 5 && (await bigPage.locator("#frame").getAttribute("src")).startsWith("first.png"),
          `the first frame shows (after ${tFirst.toFixed(1)} s more)`);
    await pollsAfter("big/big.jsonl");
    const unchanged = requested("big/big.jsonl").slice(-3);
    check(unchanged.every((l) => / 304 /.test(l)), "an unchanged manifest is answered 304, no body: " +
          JSON.stringify(unchanged.map((l) => l.slice(l.indexOf('"')))));
    await bigPage.evaluate(() => (window.splitLengths = []));
    fs.appendFileSync(bigManifest, [0, 1, 2].map((k) => bigLine(count + k, "newest.png")).join(""));
    await bigPage.waitForSelector(`body[data-frames='${count + 3}']`);
    const longest = Math.max(...await bigPage.evaluate(() => window.splitLengths));
    check(longest < 10000, `3 appended lines are taken in, the longest string split ${longest} characters`);
    check(await bigPage.getAttribute("body", "data-step") === "0", "the page stays on the first frame");
    check(pageErrors.length === 0, "no script errors on the big stream's page " + JSON.stringify(pageErrors));
  } finally {
    await browser.close();
    server.kill();
  }
}

main().then(() => {
  console.log(failures ? failures + " check(s) failed" : "all checks passed");
  process.exit(failures ? 1 : 0);
}, (e) => {
  console.error(e);
  process.exit(1);
});
