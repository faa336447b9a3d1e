// Reference outputs of the MoveNet MultiPose TF.js graph for test_vision_movenet.py (see
// ../MODEL_NOTICE.md and movenet_reference.py, which drives this script):
//   node movenet_reference.js MODEL.json IN.bin OUT_PREFIX N H W NODE [NODE ...]
// reads an int32 NHWC image (0..255) from IN.bin, runs the graph with the pure-JS CPU
// backend, writes every requested node's output as float32 to OUT_PREFIX<k>.bin and prints
// their shapes as JSON.
const fs = require('fs');
const path = require('path');
const tf = require('@tensorflow/tfjs-core');
require('@tensorflow/tfjs-backend-cpu');
const converter = require('@tensorflow/tfjs-converter');

const modelJson = process.argv[2];
const inputPath = process.argv[3];
const outputPrefix = process.argv[4];
const [n, h, w] = process.argv.slice(5, 8).map(Number);
const nodes = process.argv.slice(8);

const handler = {
  load: async () => {
    const model = JSON.parse(fs.readFileSync(modelJson));
    const manifest = model.weightsManifest;
    const dir = path.dirname(modelJson);
    const buffers = manifest[0].paths.map(p => fs.readFileSync(path.join(dir, p)));
    const all = Buffer.concat(buffers);
    const weightData = all.buffer.slice(all.byteOffset, all.byteOffset + all.byteLength);
    return {
      modelTopology: model.modelTopology,
      weightSpecs: manifest[0].weights,
      weightData,
      format: model.format,
      generatedBy: model.generatedBy,
      convertedBy: model.convertedBy,
    };
  },
};

(async () => {
  await tf.setBackend('cpu');
  const model = await converter.loadGraphModel(handler);
  const raw = fs.readFileSync(inputPath);
  const data = new Int32Array(raw.buffer, raw.byteOffset, raw.byteLength / 4);
  const input = tf.tensor4d(data, [n, h, w, 3], 'int32');
  let outs = await model.executeAsync(input, nodes);
  if (!Array.isArray(outs)) outs = [outs];
  const shapes = [];
  for (let k = 0; k < outs.length; k++) {
    const values = await outs[k].data();
    fs.writeFileSync(`${outputPrefix}${k}.bin`, Buffer.from(new Float32Array(values).buffer));
    shapes.push(outs[k].shape);
  }
  console.log(JSON.stringify(shapes));
})();
