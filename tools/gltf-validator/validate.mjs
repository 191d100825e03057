// The Khronos glTF validator on files: one JSON line per file, its issue
// counts and messages. Usage: node validate.mjs FILE.glb [FILE.glb ...]
// Exit 0 when every file was validated (the caller judges the report), 2
// when a file could not be read or was not glTF at all.
import { readFileSync } from "node:fs";
import { basename } from "node:path";
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const validator = require("gltf-validator");

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node validate.mjs FILE.glb [FILE.glb ...]");
  process.exit(2);
}
for (const file of files) {
  let report;
  try {
    const bytes = new Uint8Array(readFileSync(file));
    report = await validator.validateBytes(bytes, {
      uri: basename(file),
      maxIssues: 0,
      writeTimestamp: false,
    });
  } catch (e) {
    console.error(`${file}: ${e}`);
    process.exit(2);
  }
  const i = report.issues;
  console.log(JSON.stringify({
    file,
    validator: report.validatorVersion,
    numErrors: i.numErrors,
    numWarnings: i.numWarnings,
    numInfos: i.numInfos,
    numHints: i.numHints,
    messages: i.messages,
    info: report.info,
  }));
}
