/** Example sketches a person can start from (the repository's examples/, served with the web
 * app under examples/): one front view of each family, and two doodles. */
export interface Example {
  readonly file: string;
  readonly label: string;
}

export const EXAMPLES: readonly Example[] = [
  { file: 'tshirt.png', label: 'T-shirt' },
  { file: 'longsleeve.png', label: 'Long sleeve' },
  { file: 'tank.png', label: 'Tank top' },
  { file: 'jacket.png', label: 'Jacket' },
  { file: 'dress.png', label: 'Dress' },
  { file: 'skirt.png', label: 'Skirt' },
  { file: 'trousers.png', label: 'Trousers' },
  { file: 'shorts.png', label: 'Shorts' },
  { file: 'tshirt_doodle.png', label: 'T-shirt doodle' },
  { file: 'skirt_doodle.png', label: 'Skirt doodle' },
];

/** Where the web app serves an example sketch. */
export function exampleUrl(example: Example): string {
  return `examples/${example.file}`;
}
