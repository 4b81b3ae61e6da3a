// Fails if any given .wasm module imports from the `env` module: such an import means a
// C/Fortran symbol (a system BLAS, libc) slipped into the build and the module cannot run in
// a browser. Prints each module's size and import modules.
//
//   node scripts/check-wasm-imports.mjs path/to/a.wasm [more.wasm ...]
import { readFileSync, statSync } from "node:fs";

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: check-wasm-imports.mjs FILE.wasm...");
  process.exit(2);
}
let bad = 0;
for (const f of files) {
  const mod = new WebAssembly.Module(readFileSync(f));
  const imports = WebAssembly.Module.imports(mod);
  const fromEnv = imports.filter((i) => i.module === "env");
  const modules = [...new Set(imports.map((i) => i.module))].join(", ") || "none";
  const kib = (statSync(f).size / 1024).toFixed(0);
  console.log(`${f}: ${kib} KiB, ${imports.length} imports from [${modules}]`);
  if (fromEnv.length > 0) {
    bad += 1;
    console.error(`  imports from env: ${fromEnv.map((i) => i.name).join(", ")}`);
  }
}
if (bad > 0) {
  console.error(`${bad} module(s) import from env`);
  process.exit(1);
}
