<?xml version="1.0"?>
<opencv_storage>
<imagelist>
"left.png"
"right.png"
</imagelist>
</opencv_storage>
