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
#: ``SHOULDERS_BACK``), as a standing body's do; the rest is version 5's.
GENERATOR_VERSION = 6
#: The versions this generator can still make (``generate_garment(version=...)``).
GENERATOR_VERSIONS = (3, 4, 5, 6)
