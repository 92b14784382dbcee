// The part of three.js that the report page uses, bundled by esbuild into one classic script
// (assets/report/three.min.js, global THREE) so that the page needs no module loader and no network.
// Rebuild: npm run build:report-three (the stage "report page in Chromium" checks the committed file).
export {
  BufferAttribute,
  BufferGeometry,
  Color,
  DynamicDrawUsage,
  GridHelper,
  LineBasicMaterial,
  LineSegments,
  PerspectiveCamera,
  Points,
  PointsMaterial,
  Scene,
  Vector3,
  WebGLRenderer,
  REVISION,
} from "three";
export { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
