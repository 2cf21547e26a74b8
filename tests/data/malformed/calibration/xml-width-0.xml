<?xml version="1.0"?>
<opencv_storage>
<image_width>0</image_width>
<image_height>96</image_height>
<P1 type_id="opencv-matrix"><rows>3</rows><cols>4</cols><dt>d</dt><data>100 0 64 0 0 100 48 0 0 0 1 0</data></P1>
<P2 type_id="opencv-matrix"><rows>3</rows><cols>4</cols><dt>d</dt><data>100 0 64 -12 0 100 48 0 0 0 1 0</data></P2>
<R1 type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt><data>1 0 0 0 1 0 0 0 1</data></R1>
<R2 type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt><data>1 0 0 0 1 0 0 0 1</data></R2>
</opencv_storage>
