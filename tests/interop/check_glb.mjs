// Judge a glTF binary (.glb) with the Khronos glTF-Validator and print one JSON object on stdout.
//
// Usage: node check_glb.mjs FILE
//
// Prints the validator's issue summary (numErrors, numWarnings, numInfos, numHints, messages) plus the
// asset info it extracted (counts of meshes, primitives, vertices...). The validator is resolved from
// $LENSMOLD_NODE_DIR (a node_modules folder) when set, else from the node_modules next to this script.
// On any exception: {"error": "..."} and exit code 1.
import { readFile } from "node:fs/promises";
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";

async function main() {
  const args = process.argv.slice(2);
  if (args.length !== 1) throw new Error("usage: check_glb.mjs FILE");
  const here = path.dirname(fileURLToPath(import.meta.url));
  const nodeDir = process.env.LENSMOLD_NODE_DIR || path.join(here, "node_modules");
  // createRequire needs a file path inside the folder whose node_modules it should search.
  const validator = createRequire(path.join(nodeDir, "..", "resolve.js"))("gltf-validator");
  const bytes = new Uint8Array(await readFile(args[0]));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(args[0]),
    format: "glb",
    maxIssues: 1000,
    writeTimestamp: false,
    // A .glb that points at external resources is itself a finding; refuse to load them.
    externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri}`)),
  });
  const { numErrors, numWarnings, numInfos, numHints, messages, truncated } = report.issues;
  console.log(JSON.stringify({
    file: args[0],
    validator_version: report.validatorVersion,
    numErrors, numWarnings, numInfos, numHints, truncated,
    messages,
    info: report.info ?? null,
  }));
}

main().catch((e) => {
  console.log(JSON.stringify({ error: String(e && e.stack ? e.stack : e) }));
  process.exit(1);
});
