// Runs the original TF.js MoveNet graph (node, pure-JS @tensorflow/tfjs with
// the wasm backend) on raw RGB images and writes the tensors the PyTorch port
// is compared against. Called by make_fixture.py, which decodes and resizes
// the images (so no image codec is needed here) and packs the outputs.
//
// usage: node make_fixture.js MODEL_JSON OUT_DIR IMAGE.rgb [IMAGE.rgb ...]
//   IMAGE.rgb: raw uint8 RGB, side x side x 3, side from the model's input shape.
//   Writes OUT_DIR/<image stem>.<output index>.f32 (float32 little endian, NHWC)
//   and OUT_DIR/outputs.json (names and shapes, in output index order).
'use strict';

const fs = require('fs');
const path = require('path');
const tf = require('@tensorflow/tfjs');
const wasm = require('@tensorflow/tfjs-backend-wasm');

// Graph nodes read out, without the TF.js "StatefulPartitionedCall/" prefix.
// Why these: the two heatmaps the parity is stated on, the stride-4 feature
// map every head reads (the backbone the project builds on), the stride-32
// encoder output, and the graph's final keypoints.
const PREFIX = 'StatefulPartitionedCall/';
const FEATURES = 'center_net_mobile_net_v2fpn_feature_extractor/model_1/';
const OUTPUTS = [
  'Sigmoid_1', // centre heatmap, 1 channel (sigmoid)
  'Sigmoid', // 17 keypoint heatmaps (sigmoid)
  FEATURES + 're_lu_2/Relu', // neck output, 24 channels at stride 4
  FEATURES + 'model/out_relu/Relu6', // encoder output, 1280 channels at stride 32
  'kpt_regress_0/conv2d_6/BiasAdd', // keypoint offsets from the centre, 34 channels
  'Identity', // 1 x 1 x 17 x 3 keypoints (y, x, score)
];

async function main() {
  const [modelJson, outDir, ...images] = process.argv.slice(2);
  if (!modelJson || !outDir || images.length === 0) {
    console.error('usage: node make_fixture.js MODEL_JSON OUT_DIR IMAGE.rgb [...]');
    process.exit(2);
  }
  const wasmDir = path.dirname(require.resolve('@tensorflow/tfjs-backend-wasm/dist/tfjs-backend-wasm.wasm'));
  wasm.setWasmPaths(wasmDir + path.sep);
  await tf.setBackend('wasm');
  await tf.ready();

  const topology = JSON.parse(fs.readFileSync(modelJson, 'utf8'));
  const manifest = topology.weightsManifest[0];
  const weightData = Buffer.concat(manifest.paths.map(
    (p) => fs.readFileSync(path.join(path.dirname(modelJson), p))));
  const model = await tf.loadGraphModel(tf.io.fromMemory({
    modelTopology: topology.modelTopology,
    weightSpecs: manifest.weights,
    // A view of exactly the weight bytes (a Buffer may sit inside a larger pool).
    weightData: weightData.buffer.slice(weightData.byteOffset, weightData.byteOffset + weightData.byteLength),
    format: topology.format,
    generatedBy: topology.generatedBy,
    convertedBy: topology.convertedBy,
  }));
  const side = model.inputs[0].shape[1];
  // The graph's output node has no prefix; the inner nodes have it.
  const names = new Set(topology.modelTopology.node.map((n) => n.name));
  const nodeName = (n) => (names.has(PREFIX + n) ? PREFIX + n : n);

  fs.mkdirSync(outDir, { recursive: true });
  const shapes = {};
  for (const image of images) {
    const bytes = fs.readFileSync(image);
    if (bytes.length !== side * side * 3) {
      throw new Error(`${image}: ${bytes.length} bytes, expected ${side} x ${side} x 3`);
    }
    const input = tf.tensor4d(Int32Array.from(bytes), [1, side, side, 3], 'int32');
    const outs = model.execute(input, OUTPUTS.map(nodeName));
    const stem = path.basename(image, '.rgb');
    for (let i = 0; i < outs.length; i += 1) {
      const data = await outs[i].data();
      fs.writeFileSync(path.join(outDir, `${stem}.${i}.f32`), Buffer.from(Float32Array.from(data).buffer));
      shapes[OUTPUTS[i]] = outs[i].shape;
    }
    tf.dispose([input, ...outs]);
    console.log(`${stem}: ${OUTPUTS.length} outputs`);
  }
  fs.writeFileSync(path.join(outDir, 'outputs.json'),
    JSON.stringify({ backend: tf.getBackend(), tfjs: tf.version.tfjs, input_side: side,
      outputs: OUTPUTS.map((n) => ({ name: n, shape: shapes[n] })) }, null, 1));
}

main().catch((e) => { console.error(e); process.exit(1); });
