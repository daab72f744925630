//! Campaigns (in progress).
