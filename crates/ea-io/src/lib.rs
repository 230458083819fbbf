//! File formats of eaplan (filled in the next commit).
