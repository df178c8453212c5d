//! The zenoh session of one host, with typed messages: every payload is a `proto` type
//! encoded by `proto::codec`, decoded on arrival (a message that does not decode is an
//! error naming its key, never a panic). Publishers block when the link is congested (a slow
//! link backs the sender off instead of queueing without bound); subscriptions queue at most
//! a fixed number of messages.

use std::marker::PhantomData;
use std::time::{Duration, Instant};

use serde::Serialize;
use serde::de::DeserializeOwned;
use zenoh::Wait;
use zenoh::handlers::{FifoChannel, FifoChannelHandler};
use zenoh::qos::CongestionControl;
use zenoh::sample::{Sample, SampleKind};

use crate::config::{RemoteConfig, Side};
use crate::error::{NetError, cause};

/// `Debug` for a port: its type and key (zenoh's handles have no useful `Debug`).
macro_rules! debug_by_key {
    ($name:ident $(<$t:ident>)?) => {
        impl$(<$t>)? std::fmt::Debug for $name$(<$t>)? {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_struct(stringify!($name))
                    .field("key", &self.key)
                    .finish()
            }
        }
    };
}

/// One host's session.
#[derive(Clone)]
pub struct NetSession {
    session: zenoh::Session,
}

impl std::fmt::Debug for NetSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NetSession")
            .field("zid", &self.session.zid().to_string())
            .finish()
    }
}

fn encode<T: Serialize + ?Sized>(key: &str, value: &T) -> Result<Vec<u8>, NetError> {
    proto::codec::encode(value).map_err(|source| NetError::Codec {
        key: key.to_owned(),
        source,
    })
}

fn decode<T: DeserializeOwned>(key: &str, bytes: &[u8]) -> Result<T, NetError> {
    proto::codec::decode(bytes).map_err(|source| NetError::Codec {
        key: key.to_owned(),
        source,
    })
}

fn zerr<'a>(op: &'static str, key: &'a str) -> impl FnOnce(zenoh::Error) -> NetError + 'a {
    move |e| NetError::Zenoh {
        op,
        key: key.to_owned(),
        source: cause(e),
    }
}

impl NetSession {
    /// Opens the session of `side`: listening (learner host) or connected (actor host). An
    /// actor host whose credentials the learner host refuses, or that finds no learner host,
    /// gets [`NetError::Open`].
    pub fn open(config: &RemoteConfig, side: Side) -> Result<Self, NetError> {
        let z = config.zenoh(side)?;
        let session = zenoh::open(z).wait().map_err(|e| NetError::Open {
            endpoints: config.endpoints(side),
            source: cause(e),
        })?;
        Ok(NetSession { session })
    }

    /// This session's zenoh id, for logs.
    pub fn id(&self) -> String {
        self.session.zid().to_string()
    }

    /// A publisher on `key` that blocks on a congested link.
    pub fn publisher<T: Serialize>(&self, key: &str) -> Result<NetPublisher<T>, NetError> {
        let publisher = self
            .session
            .declare_publisher(key.to_owned())
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(zerr("declare publisher", key))?;
        Ok(NetPublisher {
            publisher,
            key: key.to_owned(),
            _t: PhantomData,
        })
    }

    /// A subscription to `key` (wildcards allowed) queueing at most `capacity` messages (a
    /// full queue holds the link back rather than growing).
    pub fn subscribe<T: DeserializeOwned>(
        &self,
        key: &str,
        capacity: usize,
    ) -> Result<NetSubscriber<T>, NetError> {
        let subscriber = self
            .session
            .declare_subscriber(key.to_owned())
            .with(FifoChannel::new(capacity.max(1)))
            .wait()
            .map_err(zerr("declare subscriber", key))?;
        Ok(NetSubscriber {
            subscriber,
            key: key.to_owned(),
            _t: PhantomData,
        })
    }

    /// Asks `key` with `request` and collects the decoded answers that arrive within
    /// `timeout`.
    pub fn query<Q: Serialize, R: DeserializeOwned>(
        &self,
        key: &str,
        request: &Q,
        timeout: Duration,
    ) -> Result<Vec<R>, NetError> {
        let replies = self
            .session
            .get(key.to_owned())
            .payload(encode(key, request)?)
            .timeout(timeout)
            .wait()
            .map_err(zerr("get", key))?;
        let mut out = Vec::new();
        while let Ok(r) = replies.recv() {
            match r.result() {
                Ok(s) => out.push(decode(key, &s.payload().to_bytes())?),
                Err(e) => tracing::warn!(key, "error reply: {:?}", e.payload().to_bytes()),
            }
        }
        Ok(out)
    }

    /// Asks `key` until an answer comes or `timeout` passes (each try waits `each`).
    pub fn query_one<Q: Serialize, R: DeserializeOwned>(
        &self,
        key: &str,
        request: &Q,
        each: Duration,
        timeout: Duration,
    ) -> Result<R, NetError> {
        let t0 = Instant::now();
        loop {
            if let Some(r) = self.query(key, request, each)?.into_iter().next() {
                return Ok(r);
            }
            if t0.elapsed() >= timeout {
                return Err(NetError::NoAnswer {
                    key: key.to_owned(),
                    waited_s: t0.elapsed().as_secs_f64(),
                });
            }
            // Nobody answered (no queryable yet, or it put the question off): ask again soon.
            std::thread::sleep(each.min(Duration::from_millis(250)));
        }
    }

    /// Answers queries on `key`.
    pub fn queryable(&self, key: &str) -> Result<NetQueryable, NetError> {
        let queryable = self
            .session
            .declare_queryable(key.to_owned())
            .wait()
            .map_err(zerr("declare queryable", key))?;
        Ok(NetQueryable {
            queryable,
            key: key.to_owned(),
        })
    }

    /// Declares this host alive under `key` until the token is dropped or the session ends
    /// (peers see it go within the lease).
    pub fn token(&self, key: &str) -> Result<Liveness, NetError> {
        let token = self
            .session
            .liveliness()
            .declare_token(key.to_owned())
            .wait()
            .map_err(zerr("declare token", key))?;
        Ok(Liveness { _token: token })
    }

    /// Watches the liveliness tokens under `key` (those alive now are reported first).
    pub fn watch(&self, key: &str) -> Result<Watch, NetError> {
        let subscriber = self
            .session
            .liveliness()
            .declare_subscriber(key.to_owned())
            .history(true)
            .with(FifoChannel::new(256))
            .wait()
            .map_err(zerr("watch", key))?;
        Ok(Watch { subscriber })
    }

    /// Closes the session (its tokens go with it).
    pub fn close(self) -> Result<(), NetError> {
        self.session
            .close()
            .wait()
            .map_err(zerr("close", "session"))
    }
}

/// Typed publisher on one key.
pub struct NetPublisher<T> {
    publisher: zenoh::pubsub::Publisher<'static>,
    key: String,
    _t: PhantomData<fn(&T)>,
}

debug_by_key!(NetPublisher<T>);

impl<T: Serialize> NetPublisher<T> {
    /// Sends `value` (blocks while the link is congested). Returns the encoded size.
    pub fn put(&mut self, value: &T) -> Result<usize, NetError> {
        // Encoded into a fresh buffer that zenoh takes over: no second copy.
        let bytes = encode(&self.key, value)?;
        let n = bytes.len();
        self.publisher
            .put(bytes)
            .wait()
            .map_err(zerr("put", &self.key))?;
        Ok(n)
    }
}

/// Typed subscription.
pub struct NetSubscriber<T> {
    subscriber: zenoh::pubsub::Subscriber<FifoChannelHandler<Sample>>,
    key: String,
    _t: PhantomData<fn() -> T>,
}

debug_by_key!(NetSubscriber<T>);

impl<T: DeserializeOwned> NetSubscriber<T> {
    /// The next message if one is queued: `(key it came on, value)`.
    pub fn try_recv(&self) -> Result<Option<(String, T)>, NetError> {
        match self.subscriber.try_recv() {
            Ok(Some(s)) => self.decode(&s).map(Some),
            Ok(None) => Ok(None),
            Err(e) => Err(zerr("receive", &self.key)(e)),
        }
    }

    /// The next message, waiting up to `timeout`.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Option<(String, T)>, NetError> {
        match self.subscriber.recv_timeout(timeout) {
            Ok(Some(s)) => self.decode(&s).map(Some),
            Ok(None) => Ok(None),
            Err(e) => Err(zerr("receive", &self.key)(e)),
        }
    }

    fn decode(&self, s: &Sample) -> Result<(String, T), NetError> {
        let key = s.key_expr().as_str().to_owned();
        let v = decode(&key, &s.payload().to_bytes())?;
        Ok((key, v))
    }
}

/// Answers queries on one key.
pub struct NetQueryable {
    queryable: zenoh::query::Queryable<FifoChannelHandler<zenoh::query::Query>>,
    key: String,
}

debug_by_key!(NetQueryable);

/// A query waiting for its answer.
pub struct Pending {
    query: zenoh::query::Query,
}

impl std::fmt::Debug for Pending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pending")
            .field("key", &self.query.key_expr().as_str())
            .finish()
    }
}

impl Pending {
    /// The key the query was made on.
    pub fn key(&self) -> &str {
        self.query.key_expr().as_str()
    }

    /// The request, decoded (a query without a payload is an error).
    pub fn request<Q: DeserializeOwned>(&self) -> Result<Q, NetError> {
        let key = self.key().to_owned();
        let bytes = self
            .query
            .payload()
            .map(|p| p.to_bytes().into_owned())
            .unwrap_or_default();
        decode(&key, &bytes)
    }

    /// Answers with `value` on `key` (a key inside the query's expression).
    pub fn reply_on<R: Serialize>(&self, key: &str, value: &R) -> Result<(), NetError> {
        let bytes = encode(key, value)?;
        self.query
            .reply(key.to_owned(), bytes)
            .wait()
            .map_err(zerr("reply", key))
    }

    /// Answers with `value` on the query's own key.
    pub fn reply<R: Serialize>(&self, value: &R) -> Result<(), NetError> {
        let key = self.key().to_owned();
        self.reply_on(&key, value)
    }
}

impl NetQueryable {
    /// The next query if one is waiting.
    pub fn try_recv(&self) -> Result<Option<Pending>, NetError> {
        match self.queryable.try_recv() {
            Ok(q) => Ok(q.map(|query| Pending { query })),
            Err(e) => Err(zerr("receive query", &self.key)(e)),
        }
    }
}

/// A liveliness token (dropping it declares this host gone).
pub struct Liveness {
    _token: zenoh::liveliness::LivelinessToken,
}

impl std::fmt::Debug for Liveness {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Liveness")
    }
}

/// What a liveliness watch saw.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seen {
    /// A token appeared (its key).
    Alive(String),
    /// A token went (its key): the host dropped it, or its link was lost.
    Gone(String),
}

/// What a liveliness sample says.
fn seen(s: &Sample) -> Seen {
    let key = s.key_expr().as_str().to_owned();
    match s.kind() {
        SampleKind::Put => Seen::Alive(key),
        SampleKind::Delete => Seen::Gone(key),
    }
}

/// A liveliness watch.
pub struct Watch {
    subscriber: zenoh::pubsub::Subscriber<FifoChannelHandler<Sample>>,
}

impl std::fmt::Debug for Watch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Watch")
    }
}

impl Watch {
    /// The next change if one is queued.
    pub fn try_recv(&self) -> Result<Option<Seen>, NetError> {
        let s = self
            .subscriber
            .try_recv()
            .map_err(zerr("watch", "liveliness"))?;
        Ok(s.as_ref().map(seen))
    }

    /// The next change, waiting up to `timeout`.
    pub fn recv_timeout(&self, timeout: Duration) -> Result<Option<Seen>, NetError> {
        let s = self
            .subscriber
            .recv_timeout(timeout)
            .map_err(zerr("watch", "liveliness"))?;
        Ok(s.as_ref().map(seen))
    }
}
