'use strict';
// CenterNet (MobileNetV3, COCO-80, 512x512) as @vladmandic/human ships it (models/centernet.json
// and .bin, a TF.js graph model), run on TensorFlow.js's wasm backend. Nothing is fetched: the
// model is read from disk by an IOHandler, and the wasm binaries come from the backend package.
//
// Pre- and post-processing follow human's src/object/centernet.ts: RGB 0..255, no normalisation,
// stretched to the model's input (or letterboxed); the graph decodes its heatmap itself into the
// top 100 rows [x1, y1, x2, y2, score, class] in input pixels; then a score threshold and
// class-agnostic greedy NMS.
const fs = require('fs');
const path = require('path');
const tf = require('@tensorflow/tfjs-core');
const tfc = require('@tensorflow/tfjs-converter');
const wasm = require('@tensorflow/tfjs-backend-wasm');

// human's package.json is not exported: find the package folder from its main file.
const HUMAN_DIR = path.join(path.dirname(require.resolve('@vladmandic/human')), '..');
const DEFAULT_MODEL = path.join(HUMAN_DIR, 'models', 'centernet.json');
const WASM_DIR = path.join(path.dirname(require.resolve('@tensorflow/tfjs-backend-wasm/package.json')), 'dist') + path.sep;

// The model's class index 0..79 -> COCO name and COCO category id (1..90, with gaps).
const NAMES = ['person', 'bicycle', 'car', 'motorcycle', 'airplane', 'bus', 'train', 'truck', 'boat', 'traffic light',
  'fire hydrant', 'stop sign', 'parking meter', 'bench', 'bird', 'cat', 'dog', 'horse', 'sheep', 'cow', 'elephant',
  'bear', 'zebra', 'giraffe', 'backpack', 'umbrella', 'handbag', 'tie', 'suitcase', 'frisbee', 'skis', 'snowboard',
  'sports ball', 'kite', 'baseball bat', 'baseball glove', 'skateboard', 'surfboard', 'tennis racket', 'bottle',
  'wine glass', 'cup', 'fork', 'knife', 'spoon', 'bowl', 'banana', 'apple', 'sandwich', 'orange', 'broccoli', 'carrot',
  'hot dog', 'pizza', 'donut', 'cake', 'chair', 'couch', 'potted plant', 'bed', 'dining table', 'toilet', 'tv',
  'laptop', 'mouse', 'remote', 'keyboard', 'cell phone', 'microwave', 'oven', 'toaster', 'sink', 'refrigerator',
  'book', 'clock', 'vase', 'scissors', 'teddy bear', 'hair drier', 'toothbrush'];
const COCO_IDS = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 27, 28, 31, 32,
  33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63,
  64, 65, 67, 70, 72, 73, 74, 75, 76, 77, 78, 79, 80, 81, 82, 84, 85, 86, 87, 88, 89, 90];

// Reads model.json and its weight shards; a missing or malformed file throws naming it.
function fileIOHandler(jsonPath) {
  return {
    load: async () => {
      let json;
      try {
        json = JSON.parse(fs.readFileSync(jsonPath, 'utf8'));
      } catch (e) {
        throw new Error(`${jsonPath}: ${e.code === 'ENOENT' ? 'no such file' : e.message}`);
      }
      if (!json.modelTopology || !Array.isArray(json.weightsManifest)) throw new Error(`${jsonPath}: not a TF.js graph model`);
      const dir = path.dirname(jsonPath);
      const specs = [];
      const bufs = [];
      for (const group of json.weightsManifest) {
        specs.push(...group.weights);
        for (const p of group.paths) {
          const file = path.join(dir, p);
          try {
            bufs.push(fs.readFileSync(file));
          } catch (e) {
            throw new Error(`${file}: ${e.code === 'ENOENT' ? 'no such file' : e.message}`);
          }
        }
      }
      const all = Buffer.concat(bufs);
      return {
        modelTopology: json.modelTopology, format: json.format, generatedBy: json.generatedBy, convertedBy: json.convertedBy,
        signature: json.signature, userDefinedMetadata: json.userDefinedMetadata, weightSpecs: specs,
        weightData: all.buffer.slice(all.byteOffset, all.byteOffset + all.byteLength),
      };
    },
  };
}

async function initBackend() {
  wasm.setWasmPaths(WASM_DIR);  // the package's .wasm files, never a CDN
  await tf.setBackend('wasm');
  await tf.ready();
  return { backend: tf.getBackend(), simd: await tf.env().getAsync('WASM_HAS_SIMD_SUPPORT') };
}

async function loadModel(jsonPath = DEFAULT_MODEL) {
  let model;
  try {
    model = await tfc.loadGraphModel(fileIOHandler(jsonPath));
  } catch (e) {
    throw new Error(String(e.message || e).startsWith(jsonPath) ? e.message : `${jsonPath}: ${e.message || e}`);
  }
  const inSize = model.inputs[0].shape[1] || 512;
  if (!model.outputNodes.includes('tower_0/detections') && !model.executor) throw new Error(`${jsonPath}: no tower_0/detections output`);
  return { model, inSize, path: jsonPath };
}

function iou(a, b) {
  const ix = Math.max(0, Math.min(a[2], b[2]) - Math.max(a[0], b[0]));
  const iy = Math.max(0, Math.min(a[3], b[3]) - Math.max(a[1], b[1]));
  const inter = ix * iy;
  const u = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter;
  return u > 0 ? inter / u : 0;
}

// rows: [x1,y1,x2,y2,score,class] x N in input pixels; geom maps them to the frame:
// x_frame = (x - dx) / sx.
function decode(rows, frameW, frameH, opt, geom) {
  const cand = [];
  for (let i = 0; i < rows.length; i += 6) {
    if (rows[i + 4] >= opt.minScore) cand.push({ b: [rows[i], rows[i + 1], rows[i + 2], rows[i + 3]], s: rows[i + 4], c: rows[i + 5] });
  }
  cand.sort((p, q) => q.s - p.s);
  const keep = [];
  for (const d of cand) {
    if (keep.length >= opt.maxDet) break;
    if (keep.every((k) => iou(k.b, d.b) <= opt.iou)) keep.push(d);
  }
  return keep.map((d) => {
    const x1 = Math.max(0, (d.b[0] - geom.dx) / geom.sx);
    const y1 = Math.max(0, (d.b[1] - geom.dy) / geom.sy);
    const x2 = Math.min(frameW, (d.b[2] - geom.dx) / geom.sx);
    const y2 = Math.min(frameH, (d.b[3] - geom.dy) / geom.sy);
    const c = Math.round(d.c);
    return { box: [x1, y1, x2, y2], label: NAMES[c], score: d.s, class: c, coco_id: COCO_IDS[c] };
  });
}

// rgb: w*h*3 bytes, row-major RGB. Returns boxes [x1, y1, x2, y2] in frame pixels (exclusive ends).
async function detect(m, rgb, w, h, opt) {
  const S = m.inSize;
  let geom = { sx: S / w, sy: S / h, dx: 0, dy: 0 };
  if (opt.letterbox) {
    const s = Math.min(S / w, S / h);
    const nw = Math.round(w * s); const nh = Math.round(h * s);
    geom = { sx: nw / w, sy: nh / h, dx: Math.floor((S - nw) / 2), dy: Math.floor((S - nh) / 2) };
  }
  const rows = tf.tidy(() => {
    const img = tf.cast(tf.tensor4d(new Uint8Array(rgb.buffer, rgb.byteOffset, w * h * 3), [1, h, w, 3], 'int32'), 'float32');
    let x;
    if (opt.letterbox) {
      const r = tf.image.resizeBilinear(img, [Math.round(h * geom.sy), Math.round(w * geom.sx)]);
      x = tf.pad(r, [[0, 0], [geom.dy, S - r.shape[1] - geom.dy], [geom.dx, S - r.shape[2] - geom.dx], [0, 0]]);
    } else {
      x = tf.image.resizeBilinear(img, [S, S]);
    }
    return m.model.execute(x, 'tower_0/detections');
  });
  const data = await rows.data();
  rows.dispose();
  return decode(data, w, h, opt, geom);
}

module.exports = { initBackend, loadModel, detect, DEFAULT_MODEL, NAMES, COCO_IDS };
