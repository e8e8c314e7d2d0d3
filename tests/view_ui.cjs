// The viewer page driven like a user (puppeteer-core with Debian's chromium, software WebGL): no page error or
// console error; the page gets ready; a click on the timeline slider moves to that frame and changes the picture;
// play advances the frame. Prints a JSON line: errors, ready, frame after the click, frame after playing, and the
// two screenshots' paths. Usage: NODE_PATH=build/viewer/node_modules node tests/view_ui.cjs PAGE.html A.png B.png
const puppeteer = require("puppeteer-core");

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

(async () => {
  const [page_path, before_png, after_png] = process.argv.slice(2);
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    args: ["--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader"],
  });
  const errors = [];
  try {
    const page = await browser.newPage();
    await page.setViewport({ width: 800, height: 500 });
    page.on("pageerror", (error) => errors.push(String(error)));
    page.on("console", (message) => { if (message.type() === "error") errors.push(message.text()); });
    await page.goto("file://" + page_path + "#play=0", { waitUntil: "load" });
    const ready = await page.waitForSelector("body[data-ready='1']", { timeout: 30000 }).then(() => true, () => false);
    await sleep(300);
    await page.screenshot({ path: before_png });
    const slider = await page.$("#frame");
    const box = await slider.boundingBox();
    await page.mouse.click(box.x + 0.6 * box.width, box.y + box.height / 2);  // 60 % along the timeline
    await sleep(300);
    const clicked = Number(await page.$eval("#frame", (e) => e.value));
    await page.screenshot({ path: after_png });
    await page.click("#play");
    await sleep(1500);
    const played = Number(await page.$eval("#frame", (e) => e.value));
    console.log(JSON.stringify({ errors, ready, clicked, played }));
  } finally {
    await browser.close();
  }
})().catch((error) => {
  console.log(JSON.stringify({ errors: [String(error)], ready: false }));
  process.exit(1);
});
