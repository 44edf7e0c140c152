import { defineConfig } from 'vite';

// The API serves dist/ at "/" (one URL for the product); in `npm run dev` /api is proxied.
export default defineConfig({
  base: '/',
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    chunkSizeWarningLimit: 1500, // vtk.js with the full colour-map presets is ~1 MB
    sourcemap: false,
  },
  server: {
    proxy: { '/api': { target: process.env.SPHLAB_API ?? 'http://127.0.0.1:8000', changeOrigin: false } },
  },
  test: {
    include: ['src/**/*.test.ts'],
    environment: 'node',
  },
} as never);
