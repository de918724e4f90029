// Run by `npm ci` (postinstall): writes dist/, the two scripts that CMake embeds into the
// identify binary (src/report/web_assets.cmake) and every HTML report inlines:
//   dist/plotly.min.js  plotly.js cartesian bundle (scatter, bar, heatmap, error bars), as shipped
//   dist/three.min.js   three.js with OrbitControls and CSS2DRenderer, bundled and minified here
// Both are made safe to inline in a <script> element (no "</script" inside).
import { build } from 'esbuild';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const require = createRequire(import.meta.url);
const dist = join(here, 'dist');
mkdirSync(dist, { recursive: true });

// "</script" would end the inline element early; "<\/script" means the same inside JS strings,
// template literals and regular expressions, the only places minified code can hold it.
const inlineSafe = (code) => code.replace(/<\/(script)/gi, '<\\/$1');

const version = (name) =>
  JSON.parse(readFileSync(join(here, 'node_modules', name, 'package.json'), 'utf8')).version;

const plotlyPath = require.resolve('plotly.js-cartesian-dist-min/plotly-cartesian.min.js');
writeFileSync(join(dist, 'plotly.min.js'), inlineSafe(readFileSync(plotlyPath, 'utf8')));

const three = await build({
  entryPoints: [join(here, 'three-entry.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  globalName: 'THREE',
  target: 'es2019',
  legalComments: 'none',
  write: false,
  logLevel: 'warning',
});
const banner = `/* three.js r${version('three')} (MIT licence, https://threejs.org), parts used by identify's report */\n`;
writeFileSync(join(dist, 'three.min.js'), banner + inlineSafe(three.outputFiles[0].text));

writeFileSync(join(dist, 'versions.json'),
  JSON.stringify({ plotly: version('plotly.js-cartesian-dist-min'), three: version('three') }) + '\n');
console.log(`identify report assets written to ${dist}`);
