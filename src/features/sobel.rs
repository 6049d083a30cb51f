//! 3x3 Sobel gradients at interior pixels (the convention of OpenCV ksize 3).
