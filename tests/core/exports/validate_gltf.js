// Validate glTF files with the Khronos glTF Validator and print each report as one line of JSON.
// Usage: node validate_gltf.js <folder holding node_modules/gltf-validator> <file.glb>...
const fs = require("fs");
const path = require("path");
const validator = require(path.resolve(process.argv[2], "node_modules", "gltf-validator"));

(async () => {
    for (const file of process.argv.slice(3)) {
        const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
            uri: file,
            maxIssues: 100,
        });
        console.log(JSON.stringify(report));
    }
})().catch((error) => {
    console.error(error);
    process.exit(1);
});
