// Reference outputs of the TF.js graph model for test_vision_convert.py (see
// ../MODEL_NOTICE.md): node tfjs_reference.js MODEL_DIR IN.bin OUT.bin N H W C
// reads float32 NHWC input, writes the float32 NHWC output, prints its shape.
// Run the TF.js graph model on a stored random input with the pure-JS CPU backend.
const fs = require('fs');
const path = require('path');
const tf = require('@tensorflow/tfjs-core');
require('@tensorflow/tfjs-backend-cpu');
const converter = require('@tensorflow/tfjs-converter');

const modelDir = process.argv[2];
const inputPath = process.argv[3];
const outputPath = process.argv[4];
const [n, h, w, c] = process.argv.slice(5, 9).map(Number);

const handler = {
  load: async () => {
    const model = JSON.parse(fs.readFileSync(path.join(modelDir, 'model.json')));
    const manifest = model.weightsManifest;
    const buffers = manifest[0].paths.map(p => fs.readFileSync(path.join(modelDir, p)));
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
  const data = new Float32Array(raw.buffer, raw.byteOffset, raw.byteLength / 4);
  const input = tf.tensor4d(data, [n, h, w, c]);
  const out = model.execute(input);
  const values = await out.data();
  console.log(JSON.stringify(out.shape));
  fs.writeFileSync(outputPath, Buffer.from(values.buffer));
})();
