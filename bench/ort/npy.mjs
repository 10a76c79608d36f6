// NumPy .npy reading and writing for the ORT scripts (ort_bench.mjs, ort_run.mjs).
import { readFileSync, writeFileSync } from 'node:fs';

// .npy (versions 1-3): returns {type, dims, data} for ort.Tensor.
export function readNpy(path) {
  const buf = readFileSync(path);
  if (buf.length < 10 || buf.toString('latin1', 0, 6) !== '\x93NUMPY') throw new Error(`${path}: not a .npy file`);
  const major = buf[6];
  const hlen = major === 1 ? buf.readUInt16LE(8) : buf.readUInt32LE(8);
  const hstart = major === 1 ? 10 : 12;
  const header = buf.toString('latin1', hstart, hstart + hlen);
  const descr = /'descr':\s*'([^']+)'/.exec(header)?.[1];
  const fortran = /'fortran_order':\s*True/.test(header);
  const shapeText = /'shape':\s*\(([^)]*)\)/.exec(header)?.[1];
  if (!descr || shapeText === undefined) throw new Error(`${path}: unreadable .npy header`);
  if (fortran) throw new Error(`${path}: Fortran order; save with np.ascontiguousarray`);
  const dims = shapeText.split(',').map((s) => s.trim()).filter((s) => s.length).map(Number);
  const types = {
    '<f4': ['float32', Float32Array], '<i8': ['int64', BigInt64Array], '<i4': ['int32', Int32Array],
    '|u1': ['uint8', Uint8Array], '|i1': ['int8', Int8Array], '|b1': ['bool', Uint8Array],
  };
  const t = types[descr];
  if (!t) throw new Error(`${path}: dtype '${descr}' not supported`);
  const off = hstart + hlen;
  const count = dims.reduce((x, y) => x * y, 1);
  // Copy so the typed array is aligned whatever the header length.
  const bytes = buf.subarray(off, off + count * t[1].BYTES_PER_ELEMENT);
  const data = new t[1](count);
  new Uint8Array(data.buffer).set(bytes);
  return { type: t[0], dims, data };
}

// Writes an ort.Tensor-like {type, dims, data} as a version-1 .npy file.
export function writeNpy(path, tensor) {
  const descr = {
    float32: '<f4', int64: '<i8', int32: '<i4', uint8: '|u1', int8: '|i1', bool: '|b1',
  }[tensor.type];
  if (!descr) throw new Error(`${path}: cannot write dtype '${tensor.type}'`);
  const dims = tensor.dims.map(Number);
  const shape = dims.length === 1 ? `(${dims[0]},)` : `(${dims.join(', ')})`;
  let header = `{'descr': '${descr}', 'fortran_order': False, 'shape': ${shape}, }`;
  // The magic, version and length (10 bytes) plus the header end on a 64-byte boundary with '\n'.
  header += ' '.repeat(63 - ((10 + header.length) % 64)) + '\n';
  const head = Buffer.alloc(10);
  head.write('\x93NUMPY', 0, 'latin1');
  head[6] = 1;
  head[7] = 0;
  head.writeUInt16LE(header.length, 8);
  const data = tensor.data;
  const body = Buffer.from(data.buffer, data.byteOffset, data.byteLength);
  writeFileSync(path, Buffer.concat([head, Buffer.from(header, 'latin1'), body]));
}
