// Loads the map served by `jmpp live --http` in headless Chromium and checks what a person
// would see: as many tracks drawn as the engine has live, a clicked track's class in the
// panel (the engine's class for it), the legend's counts summing to the live tracks; writes a
// screenshot. Usage: node check.mjs URL SCREENSHOT.png
import { chromium } from "playwright-core";

const [url, screenshot] = process.argv.slice(2);
const fail = (message) => { console.error("browser check FAILED: " + message); process.exit(1); };
const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || "/usr/bin/chromium", args: ["--no-sandbox"] });
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForSelector("body[data-ready='1']", { timeout: 20000 });
  // A static page (`jmpp map`) carries its data; a live one asks the server.
  const isStatic = await page.evaluate(() => !!window.JMPP_SNAPSHOT);
  const api = async (path) => isStatic
    ? page.evaluate((p) => p === "/api/stats" ? window.JMPP_SNAPSHOT.stats
        : window.JMPP_SNAPSHOT.details[decodeURIComponent(p.slice("/api/tracks/".length))], path)
    : (await fetch(new URL(path, url))).json();
  const stats = await api("/api/stats");
  const live = stats.live_tracks;
  if (!(live > 0)) fail(`the engine has no live tracks (${live})`);
  await page.waitForFunction((n) => document.getElementById("drawn-tracks").textContent === String(n), live, { timeout: 20000 })
    .catch(async () => fail(`drawn ${await page.textContent("#drawn-tracks")} tracks, the engine has ${live} live`));
  const legendTotal = await page.$$eval("#legend div", (rows) => rows.reduce((s, r) => s + Number(r.lastElementChild.textContent), 0));
  if (legendTotal !== live) fail(`the legend counts ${legendTotal} tracks, the engine has ${live}`);

  // Click the first track where it is drawn, as a person would.
  const keys = await page.evaluate(() => window.jmppMap.keys());
  const key = keys[0];
  const [x, y] = await page.evaluate((k) => window.jmppMap.trackPosition(k), key);
  await page.mouse.click(x, y);
  await page.waitForSelector("#selected-class", { timeout: 10000 });
  const shown = (await page.textContent("#selected-class")).trim();
  const shownTrack = (await page.textContent("#selected-track")).trim();
  const detail = await api("/api/tracks/" + encodeURIComponent(key));
  if (detail.track !== shownTrack) fail(`clicked ${key}, the panel shows track ${shownTrack}`);
  const expected = detail.class == null ? "unclassified" : detail.class;
  if (!shown.startsWith(expected)) fail(`the panel says class "${shown}" for ${shownTrack}, the API "${expected}"`);
  await page.screenshot({ path: screenshot });
  if (errors.length) fail("errors on the page: " + errors.join("; "));
  console.log(`browser check (${isStatic ? "static page" : "live"}): ${live} tracks drawn (= live), legend total ${legendTotal}, ` +
    `clicked ${shownTrack}: class "${shown}" as the API says; screenshot ${screenshot}`);
} finally {
  await browser.close();
}
