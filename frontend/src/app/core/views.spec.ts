import { CameraJson } from './api.models';
import { TRAINING_FRONT, facesView } from './views';

const at = (position: number[], target = [0, 0, 0]) =>
  ({ position, target }) as unknown as CameraJson;

describe('facesView', () => {
  it('tells a camera level on a named view from one turned or raised off it', () => {
    expect(facesView(TRAINING_FRONT, 'front')).toBe(true);
    expect(facesView(TRAINING_FRONT, 'side')).toBe(false);
    expect(facesView(at([3.1, 0.2, -0.05], [0.1, 0.2, -0.05]), 'side')).toBe(true);
    expect(facesView(at([3, 0, 0.1]), 'side')).toBe(false); // turned a little
    expect(facesView(at([3, 0.1, 0]), 'side')).toBe(false); // raised a little
    expect(facesView(at([-3, 0, 0]), 'side')).toBe(false); // the right side, not the left
    expect(facesView(at([0, 0, 0]), 'front')).toBe(false); // no direction at all
  });
});
