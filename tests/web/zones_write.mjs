// Round-trip test, writer side: the web UI's own zone writer (web/js/zone_files.js) turns a
// fixed set of drawn zones into the files the UI downloads (zones.yaml + masks). Writes them and
// the zones as drawn (zones.json) into the folder given; tests/maps/zones_roundtrip_test.py
// reads them back with Nav2's rules (its own reader) and with safenav's loader.
import { mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { buildZoneFiles } from '../../web/js/zone_files.js';

const out = process.argv[2];
mkdirSync(out, { recursive: true });
// A grid like the depot's: 0.05 m cells, an off-grid origin.
const grid = { width: 160, height: 120, resolution: 0.05, origin: [-2.33, -1.71, 0] };
const zones = [
  { shape: 'rect', kind: 'keepout', value: 100, points: [[-1.0, -1.0], [1.02, 0.5]] },
  { shape: 'polygon', kind: 'keepout', value: 60, points: [[2.0, 1.0], [4.9, 1.3], [3.1, 3.6]] },
  { shape: 'polygon', kind: 'keepout', value: 100, points: [[0.5, 0.2], [2.5, 0.4], [2.6, 2.0], [1.0, 1.5]] },
  { shape: 'rect', kind: 'speed', value: 0.3, points: [[3.0, -1.5], [5.5, 0.5]] },
  { shape: 'polygon', kind: 'speed', value: 0.55, points: [[-2.0, 2.0], [0.0, 2.2], [-0.4, 3.9], [-1.9, 3.6]] },
  { shape: 'rect', kind: 'speed', value: 0.12, points: [[4.0, 0.0], [5.0, 3.0]] },
];
const built = await buildZoneFiles(zones, grid);
writeFileSync(join(out, 'zones.yaml'), built.zonesYaml);
for (const m of built.masks) {
  writeFileSync(join(out, m.yamlName), m.yaml);
  writeFileSync(join(out, m.imageName), m.png);
}
writeFileSync(join(out, 'zones.json'), JSON.stringify({ grid, zones }));
