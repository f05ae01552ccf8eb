"""The procedural garment generator's versions (no imports: the command line reads them)."""

#: Version of the procedural garment generator: garments of one (family, seed) change with it.
#: 2: flutes, straighter flared skirts, flatter skirts, rounder t-shirt hems (sets built before
#: have no ``generator`` in dataset.json and read as 1). 3: t-shirts', long sleeves' and dresses'
#: sleeves hang flatter (depth/height 0.45-0.95, was 0.75-0.95), t-shirts' necklines reach
#: deeper (up to 20 cm, was 15), long-sleeve tops reach tunic length (hem up to 40 cm below the
#: waist, was 16) and dresses' sleeves reach the wrist (8-60 cm, was 8-24). 4: a garment's torso
#: holds its body (``generate.hold_body``): no cross-section is less deep than the body's
#: plus ``generate.BODY_CLEARANCE_CM`` (in version 3 the chests of about half the t-shirts and
#: dresses ran inside the body); garments that were deep enough are unchanged. 5: a top's front
#: slopes back above the bust (``generate.slope_front``: its depth at the neck's height 0.25-0.6
#: of what the pattern gives, ``FRONT_SLOPE``), as worn tops' fronts do; skirts, trousers and
#: shorts are unchanged, and a top's other parameters are those of version 4. 6: a top's
#: shoulders and neck lie behind its chest (``generate.shift_shoulders_back``: everything above
#: the armpit moved back, by 0.04-0.16 of the body's chest depth at the neck's height,
#: ``SHOULDERS_BACK``), as a standing body's do; the rest is version 5's. 7: skirts' and
#: dresses' flutes are a cone's (``cloth.flute``'s ``cone``): they grow in a straight line
#: below where they start (a bell's smoothstep before) and are one round wave (no second,
#: zig-zag wave), and flared skirts' are deeper (``generate.CONE_FLUTES``: circle 0.16-0.32, was
#: 0.08-0.2; a-line 0.05-0.15, was 0.03-0.1; dresses 0-0.2, was 0-0.12), as real circle skirts
#: hang in 8-10 deep round lobes (``benchmarks/data_gap.py``); tops, trousers and shorts and
#: every other parameter are version 6's.
GENERATOR_VERSION = 7
#: The versions this generator can still make (``generate_garment(version=...)``).
GENERATOR_VERSIONS = (3, 4, 5, 6, 7)
