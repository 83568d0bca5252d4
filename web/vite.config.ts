import { defineConfig } from 'vite';

// The page is served from any path (softstep serve, vite preview, a file server): relative URLs.
export default defineConfig({
  base: './',
  build: { outDir: 'dist', emptyOutDir: true, target: 'es2022', chunkSizeWarningLimit: 1500 },
  // The diagnosis worker imports the engine as an ES module, as the page does.
  worker: { format: 'es' },
});
