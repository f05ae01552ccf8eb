/** Hands `blob` to the browser as a download named `filename`. */
export function saveFile(blob: Blob, filename: string): void {
  const url = URL.createObjectURL(blob);
  const link = document.createElement('a');
  link.href = url;
  link.download = filename;
  link.hidden = true;
  document.body.append(link);
  link.click();
  link.remove();
  // The download has taken its copy once the click's task has run.
  setTimeout(() => URL.revokeObjectURL(url));
}

/** The file name of a garment's download: its name (characters a file name cannot hold made
 * dashes) or its id, then the version, as the server names the files it sends. */
export function meshFileName(
  garment: { readonly id: string; readonly name: string | null },
  version: number,
  format: string,
): string {
  const named = garment.name?.replace(/[\\/:*?"<>|%;]+/g, '-').replace(/^[ .-]+|[ .-]+$/g, '');
  const stem = garment.name === null ? `garment-${garment.id}` : named || 'garment';
  return `${stem}-v${version}.${format}`;
}
