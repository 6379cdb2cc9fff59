// A foxglove.Grid of INT8 occupancy (the recorded /map) as the UI's map message: a PNG in the
// map_server greys the live server serves (free 254, occupied 0, unknown 205), handed to
// MapLayer as a Blob (meta.blob). Grid row 0 lies at the origin (the bottom of the image).
import { yawOf } from './foxglove_frames.js';

/** The grey of one occupancy value (-1 unknown, 0..100 %). */
export function greyOf(occupancy) {
  if (occupancy < 0) return 205;
  return Math.round(254 - (254 * Math.min(occupancy, 100)) / 100);
}

export async function gridToMapMeta(grid) {
  const w = grid.column_count;
  const bytes = Uint8Array.from(atob(grid.data), (c) => c.charCodeAt(0));
  const h = Math.floor(bytes.length / (grid.row_stride || w));
  const image = new ImageData(w, h);
  for (let row = 0; row < h; row++) {
    for (let col = 0; col < w; col++) {
      const v = (bytes[row * grid.row_stride + col * grid.cell_stride] << 24) >> 24; // INT8
      const g = greyOf(v);
      const at = ((h - 1 - row) * w + col) * 4;
      image.data[at] = image.data[at + 1] = image.data[at + 2] = g;
      image.data[at + 3] = 255;
    }
  }
  const canvas = new OffscreenCanvas(w, h);
  canvas.getContext('2d').putImageData(image, 0, 0);
  const blob = await canvas.convertToBlob({ type: 'image/png' });
  return {
    type: 'map', image: `recording:/map#${grid.data.length}`, blob, width: w, height: h, resolution: grid.cell_size.x,
    origin: [grid.pose.position.x, grid.pose.position.y, yawOf(grid.pose.orientation)], version: 0, source: 'recording',
  };
}
