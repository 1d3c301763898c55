using System.Buffers;
using System.Globalization;
using System.Net;
using System.Reflection;
using System.Security.Cryptography;
using System.Text;
using System.Text.Json;
using System.Threading.Channels;
using Microsoft.AspNetCore.Builder;
using Microsoft.AspNetCore.Hosting;
using Microsoft.AspNetCore.Hosting.Server;
using Microsoft.AspNetCore.Hosting.Server.Features;
using Microsoft.AspNetCore.Http;
using Microsoft.AspNetCore.Http.Features;
using Microsoft.Extensions.DependencyInjection;
using Microsoft.Extensions.Hosting;

namespace Clumsy.Dashboard;

/// <summary>
/// The live dashboard: a web page (embedded in this assembly) showing the vehicles added with
/// <see cref="Add"/> on a map, with their rows and tick timing, updated over server-sent events
/// (<c>GET /api/events</c>) every <see cref="DashboardOptions.UpdateInterval"/>, and buttons that act on
/// them (<c>POST /api/vehicles/{id}/{pause|resume|cancel|estop}</c>).
/// </summary>
/// <remarks>
/// <para><b>Endpoints.</b> <c>GET /</c> the page; <c>GET /api/state</c> the latest update as JSON;
/// <c>GET /api/scene</c> footprints, planned paths, obstacles and trails; <c>GET /api/events</c> the
/// stream (<c>event: scene</c> first and whenever a scene changes, then <c>event: state</c> at each
/// update); <c>POST /api/vehicles/{id}/{command}</c> a button, answered with JSON
/// <c>{"ok":…,"message":…}</c> (200 done, 409 refused by the vehicle, 404 no such vehicle or command).</para>
/// <para><b>Security.</b> It listens where <see cref="DashboardOptions.Url"/> says, by default on
/// loopback only. Every POST needs the header <c>X-Clumsy-Request: 1</c> (a page of another site cannot
/// send it without the browser asking first, which this server never allows), and, when
/// <see cref="RequiresToken"/> (always when bound beyond loopback), the header <c>X-Clumsy-Token</c>
/// with <see cref="Token"/>; a request without them gets 403 and nothing changes. Without a token, only
/// requests naming a loopback host are served (no DNS rebinding).</para>
/// <para><b>Threads.</b> Thread-safe. Updates run on a timer of <see cref="DashboardOptions.TimeProvider"/>,
/// one at a time; requests on Kestrel's threads. <see cref="DisposeAsync"/> ends the streams and stops
/// the server within a few seconds.</para>
/// </remarks>
public sealed class DashboardServer : IAsyncDisposable
{
    private static readonly byte[] s_keepAlive = Encoding.UTF8.GetBytes(": keep-alive\n\n");
    private static readonly JsonWriterOptions s_json = new() { Indented = false, SkipValidation = true };

    private readonly DashboardOptions _options;
    private readonly WebApplication _app;
    private readonly Lock _lock = new();
    private readonly byte[] _token;
    private VehicleTracker[] _trackers = [];
    private Subscriber[] _subscribers = [];
    private ITimer? _timer;
    private IDashboardTimeline? _timeline;
    private int _updating;
    private long _sequence;
    private long _sceneVersion;
    private long _commands;
    private byte[] _stateJson = "{\"seq\":0,\"vehicles\":[]}"u8.ToArray();
    private byte[] _sceneJson = "{\"version\":0,\"vehicles\":[]}"u8.ToArray();
    private int _disposed;

    private DashboardServer(DashboardOptions options, WebApplication app, string token)
    {
        _options = options;
        _app = app;
        Token = token;
        _token = Encoding.UTF8.GetBytes(token);
        RequiresToken = TokenRequired(options);
    }

    /// <summary>Whether a server with these options requires the token: asked for, or bound beyond loopback.</summary>
    internal static bool TokenRequired(DashboardOptions options) => options.RequireToken || !DashboardOptions.IsLoopback(options.Url);

    /// <summary>Where it listens, with the port it got (when <see cref="DashboardOptions.Url"/> asked for port 0).</summary>
    public Uri Address { get; private set; } = DashboardOptions.DefaultUrl;

    /// <summary>The page's address to open: <see cref="Address"/>, with <c>?token=</c> when a token is required.</summary>
    public Uri PageAddress => RequiresToken ? new Uri(Address, "/?token=" + Uri.EscapeDataString(Token)) : Address;

    /// <summary>Whether control actions need <see cref="Token"/>: <see cref="DashboardOptions.RequireToken"/>, or bound beyond loopback.</summary>
    public bool RequiresToken { get; }

    /// <summary>The token control actions need when <see cref="RequiresToken"/> (the one given, or a random one).</summary>
    public string Token { get; }

    /// <summary>How many updates have been made.</summary>
    public long Updates => Interlocked.Read(ref _sequence);

    /// <summary>How many event streams are open.</summary>
    public int Subscribers
    {
        get
        {
            lock (_lock)
            {
                return _subscribers.Length;
            }
        }
    }

    /// <summary>Starts the server and its updates.</summary>
    /// <param name="options">Where and how; null: the defaults (http://127.0.0.1:5080/).</param>
    /// <param name="cancellationToken">Cancels the start.</param>
    /// <returns>The running server; dispose it to stop it.</returns>
    /// <exception cref="ArgumentException">The options are invalid.</exception>
    /// <exception cref="IOException">The address is in use or cannot be bound.</exception>
    public static async Task<DashboardServer> StartAsync(DashboardOptions? options = null, CancellationToken cancellationToken = default)
    {
        options ??= new DashboardOptions();
        options.Validate();
        string token = options.Token ?? Convert.ToHexStringLower(RandomNumberGenerator.GetBytes(16));
        WebApplicationBuilder builder = WebApplication.CreateEmptyBuilder(new WebApplicationOptions { ApplicationName = "Clumsy.Dashboard" });
        builder.WebHost.UseKestrelCore();

        // Not the host's console lifetime: it would take Ctrl-C and SIGTERM for itself (stopping this server
        // only) from the program that runs the vehicles, which must hear them to stop its queue first.
        builder.Services.AddSingleton<IHostLifetime, QuietLifetime>();
        builder.WebHost.ConfigureKestrel(k =>
        {
            k.AddServerHeader = false;
            int port = options.Url.Port;
            string host = options.Url.Host.Trim('[', ']');
            if (string.Equals(host, "localhost", StringComparison.OrdinalIgnoreCase))
            {
                k.Listen(IPAddress.Loopback, port);
            }
            else
            {
                k.Listen(IPAddress.Parse(host), port);
            }
        });
        WebApplication app = builder.Build();
        var server = new DashboardServer(options, app, token);
        app.Run(server.HandleAsync);
        try
        {
            await app.StartAsync(cancellationToken).ConfigureAwait(false);
        }
        catch (Exception ex) when (ex is not OperationCanceledException and not IOException)
        {
            await app.DisposeAsync().ConfigureAwait(false);
            throw new IOException($"The dashboard could not listen on {options.Url}: {ex.Message}", ex);
        }
        catch
        {
            await app.DisposeAsync().ConfigureAwait(false);
            throw;
        }

        string? bound = app.Services.GetRequiredService<IServer>().Features.Get<IServerAddressesFeature>()?.Addresses.FirstOrDefault();
        if (bound is not null && Uri.TryCreate(bound, UriKind.Absolute, out Uri? address))
        {
            server.Address = new UriBuilder(options.Url) { Port = address.Port }.Uri;
        }

        TimeProvider time = options.TimeProvider ?? TimeProvider.System;
        server._timer = time.CreateTimer(static s => ((DashboardServer)s!).OnTimer(), server, options.UpdateInterval, options.UpdateInterval);
        return server;
    }

    /// <summary>Adds a vehicle to the page (at the next update).</summary>
    /// <param name="vehicle">The vehicle.</param>
    /// <exception cref="ArgumentNullException"><paramref name="vehicle"/> is null.</exception>
    /// <exception cref="ArgumentException">A vehicle with the same id is there already.</exception>
    /// <exception cref="ObjectDisposedException">The server is disposed.</exception>
    public void Add(DashboardVehicle vehicle)
    {
        ArgumentNullException.ThrowIfNull(vehicle);
        ObjectDisposedException.ThrowIf(Volatile.Read(ref _disposed) != 0, this);
        lock (_lock)
        {
            if (_trackers.Any(t => t.Vehicle.Id == vehicle.Id))
            {
                throw new ArgumentException($"A vehicle '{vehicle.Id}' is on the dashboard already.", nameof(vehicle));
            }

            _trackers = [.. _trackers, new VehicleTracker(vehicle, _options.TrailPoints)];
        }
    }

    /// <summary>Takes a vehicle off the page.</summary>
    /// <param name="id">Its id.</param>
    /// <returns>Whether it was there.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="id"/> is null.</exception>
    public bool Remove(string id)
    {
        ArgumentNullException.ThrowIfNull(id);
        lock (_lock)
        {
            int before = _trackers.Length;
            _trackers = [.. _trackers.Where(t => t.Vehicle.Id != id)];
            if (_trackers.Length != before)
            {
                _sceneVersion++;
                return true;
            }

            return false;
        }
    }

    /// <summary>Gives the page a timeline to scrub (a replay), or takes it away (null).</summary>
    /// <param name="timeline">The timeline, or null.</param>
    public void SetTimeline(IDashboardTimeline? timeline) => Volatile.Write(ref _timeline, timeline);

    /// <summary>Makes one update now (as the timer does): reads every vehicle and sends the result to every stream.</summary>
    /// <remarks>A test hook (a program that drives time itself gives <see cref="DashboardOptions.TimeProvider"/>); an update already running makes this return at once.</remarks>
    internal void UpdateNow() => OnTimer();

    /// <summary>Ends the streams and stops the server.</summary>
    /// <returns>When it has stopped.</returns>
    public async ValueTask DisposeAsync()
    {
        if (Interlocked.Exchange(ref _disposed, 1) != 0)
        {
            return;
        }

        if (_timer is not null)
        {
            await _timer.DisposeAsync().ConfigureAwait(false);
        }

        Subscriber[] subscribers;
        lock (_lock)
        {
            subscribers = _subscribers;
            _subscribers = [];
        }

        foreach (Subscriber s in subscribers)
        {
            s.Channel.Writer.TryComplete();
        }

        using (var cts = new CancellationTokenSource(TimeSpan.FromSeconds(5)))
        {
            try
            {
                await _app.StopAsync(cts.Token).ConfigureAwait(false);
            }
            catch (OperationCanceledException)
            {
                // Connections that did not close in time are dropped by the dispose below.
            }
        }

        await _app.DisposeAsync().ConfigureAwait(false);
    }

    /// <summary>One update: capture every vehicle, write the state (and the scene if it changed), send them.</summary>
    private void OnTimer()
    {
        if (Interlocked.Exchange(ref _updating, 1) != 0 || Volatile.Read(ref _disposed) != 0)
        {
            return;
        }

        long started = System.Diagnostics.Stopwatch.GetTimestamp();
        try
        {
            VehicleTracker[] trackers;
            lock (_lock)
            {
                trackers = _trackers;
            }

            // Tick statistics of at most TicksPerUpdate vehicles an update, in turn (reading them scans a
            // task's histograms: 100 vehicles read every update cost 15 % of a core, measured); poses always.
            long seq = Interlocked.Increment(ref _sequence);
            int every = Math.Max(1, (trackers.Length + TicksPerUpdate - 1) / TicksPerUpdate);
            bool sceneChanged = false;
            for (int i = 0; i < trackers.Length; i++)
            {
                sceneChanged |= trackers[i].Update(refreshTicks: (seq + i) % every == 0);
            }

            byte[] state = WriteState(trackers, seq);
            Volatile.Write(ref _stateJson, state);
            byte[]? sceneEvent = null;
            long sceneVersion;
            lock (_lock)
            {
                if (sceneChanged)
                {
                    _sceneVersion++;
                }

                sceneVersion = _sceneVersion;
            }

            if (sceneVersion != Volatile.Read(ref _sentSceneVersion))
            {
                byte[] scene = WriteScene(trackers, sceneVersion);
                Volatile.Write(ref _sceneJson, scene);
                Volatile.Write(ref _sentSceneVersion, sceneVersion);
                sceneEvent = Event("scene", scene);
            }

            Subscriber[] subscribers;
            lock (_lock)
            {
                subscribers = _subscribers;
            }

            if (subscribers.Length == 0)
            {
                return;
            }

            byte[] stateEvent = Event("state", state);
            foreach (Subscriber s in subscribers)
            {
                if (sceneEvent is not null)
                {
                    s.Channel.Writer.TryWrite(sceneEvent);
                }

                s.Channel.Writer.TryWrite(stateEvent);
            }
        }
#pragma warning disable CA1031 // A timer callback must not throw (on a virtual clock's timer thread it would end the process); the next update tries again.
        catch (Exception)
#pragma warning restore CA1031
        {
        }
        finally
        {
            Interlocked.Add(ref _updateTicks, System.Diagnostics.Stopwatch.GetTimestamp() - started);
            Volatile.Write(ref _updating, 0);
        }
    }

    private long _sentSceneVersion = -1;

    /// <summary>How many vehicles' tick statistics one update reads at most: each vehicle's every ⌈n / 10⌉ updates (every update up to 10 vehicles, twice a second for 100).</summary>
    private const int TicksPerUpdate = 10;

    /// <summary>Stopwatch ticks spent in updates, for <see cref="UpdateTime"/>.</summary>
    private long _updateTicks;

    /// <summary>The wall-clock time spent making updates so far (reading the vehicles, writing and queueing the JSON); the benchmark reads it.</summary>
    internal TimeSpan UpdateTime => System.Diagnostics.Stopwatch.GetElapsedTime(0, Interlocked.Read(ref _updateTicks));

    private static byte[] Event(string name, byte[] json)
    {
        byte[] head = Encoding.ASCII.GetBytes("event: " + name + "\ndata: ");
        var e = new byte[head.Length + json.Length + 2];
        head.CopyTo(e, 0);
        json.CopyTo(e, head.Length);
        e[^2] = (byte)'\n';
        e[^1] = (byte)'\n';
        return e;
    }

    /// <summary>The state of every vehicle at update <paramref name="seq"/>.</summary>
    private byte[] WriteState(VehicleTracker[] trackers, long seq)
    {
        var buffer = new ArrayBufferWriter<byte>(1024 + (trackers.Length * 512));
        using (var w = new Utf8JsonWriter(buffer, s_json))
        {
            w.WriteStartObject();
            w.WriteNumber("seq", seq);
            w.WriteNumber("wall", DateTimeOffset.UtcNow.ToUnixTimeMilliseconds()); // when this update was made (the page's staleness, the benchmark's latency)
            w.WriteNumber("sceneVersion", Volatile.Read(ref _sceneVersion));
            w.WriteBoolean("requiresToken", RequiresToken);
            if (Volatile.Read(ref _timeline) is { } timeline)
            {
                w.WriteStartObject("timeline");
                w.WriteNumber("t", Math.Round(timeline.Position.TotalSeconds, 3));
                w.WriteNumber("duration", Math.Round(timeline.Duration.TotalSeconds, 3));
                w.WriteBoolean("playing", timeline.Playing);
                w.WriteEndObject();
            }

            w.WriteStartArray("vehicles");
            foreach (VehicleTracker t in trackers)
            {
                WriteVehicle(w, t);
            }

            w.WriteEndArray();
            w.WriteEndObject();
        }

        return buffer.WrittenSpan.ToArray();
    }

    private static void WriteVehicle(Utf8JsonWriter w, VehicleTracker t)
    {
        w.WriteStartObject();
        w.WriteString("id", t.Vehicle.Id);
        if (t.CaptureError is { } error)
        {
            w.WriteString("error", error);
        }

        if (t.Frame is { } f)
        {
            w.WriteNumber("t", Math.Round(f.Time.TotalSeconds, 3));
            w.WriteNumber("x", Math.Round(f.X, 1));
            w.WriteNumber("y", Math.Round(f.Y, 1));
            w.WriteNumber("heading", Math.Round(f.Heading, 4));
            w.WriteNumber("speed", Math.Round(f.Speed, 1));
            w.WriteNumber("commandedSpeed", Math.Round(f.CommandedSpeed, 1));
            w.WriteNumber("steering", Math.Round(f.SteeringAngle, 4));
            w.WriteNumber("commandedSteering", Math.Round(f.CommandedSteeringAngle, 4));
            w.WriteString("state", f.State);
            w.WriteString("activity", f.Activity);
            w.WriteString("remark", f.Remark);
            w.WriteStartArray("rows");
            foreach (DashboardRow r in f.Rows)
            {
                w.WriteStartObject();
                w.WriteNumber("index", r.Index);
                w.WriteString("name", r.Name);
                w.WriteString("state", r.State);
                w.WriteStartArray("actions");
                foreach (string a in r.Actions)
                {
                    w.WriteStringValue(a);
                }

                w.WriteEndArray();
                if (r.Error is not null)
                {
                    w.WriteString("error", r.Error);
                }

                w.WriteEndObject();
            }

            w.WriteEndArray();
        }

        TickView k = t.Ticks;
        w.WriteStartObject("ticks");
        w.WriteNumber("count", k.Count);
        w.WriteNumber("overruns", k.Overruns);
        w.WriteNumber("p50Ms", k.P50Ns / 1e6);
        w.WriteNumber("p99Ms", k.P99Ns / 1e6);
        w.WriteNumber("maxMs", k.MaxNs / 1e6);
        w.WriteBoolean("fresh", k.Fresh);
        if (k.WindowMaxNs is long window)
        {
            w.WriteNumber("windowMaxMs", window / 1e6);
        }
        else
        {
            w.WriteNull("windowMaxMs");
        }

        w.WriteEndObject();
        w.WriteStartArray("stops");
        foreach (StopMark s in t.Stops)
        {
            w.WriteStartObject();
            w.WriteNumber("t", Math.Round(s.Time, 3));
            w.WriteNumber("x", Math.Round(s.X, 1));
            w.WriteNumber("y", Math.Round(s.Y, 1));
            w.WriteString("why", s.Why);
            w.WriteString("task", s.Task);
            w.WriteEndObject();
        }

        w.WriteEndArray();
        if (t.LastResult is { } result)
        {
            w.WriteStartObject("lastCommand");
            w.WriteString("command", result.Command);
            w.WriteBoolean("ok", result.Result.Accepted);
            w.WriteString("message", result.Result.Message);
            w.WriteNumber("seq", result.Sequence);
            w.WriteEndObject();
        }

        w.WriteEndObject();
    }

    /// <summary>Every vehicle's scene and trail.</summary>
    private static byte[] WriteScene(VehicleTracker[] trackers, long version)
    {
        var buffer = new ArrayBufferWriter<byte>(4096);
        using (var w = new Utf8JsonWriter(buffer, s_json))
        {
            w.WriteStartObject();
            w.WriteNumber("version", version);
            w.WriteStartArray("vehicles");
            foreach (VehicleTracker t in trackers)
            {
                w.WriteStartObject();
                w.WriteString("id", t.Vehicle.Id);
                if (t.Scene is { } s)
                {
                    w.WriteNumber("wheelbase", s.Wheelbase);
                    w.WriteNumber("frontOverhang", s.FrontOverhang);
                    w.WriteNumber("rearOverhang", s.RearOverhang);
                    w.WriteNumber("width", s.Width);
                    w.WriteStartArray("paths");
                    foreach (DashboardPath p in s.Paths)
                    {
                        w.WriteStartObject();
                        w.WriteString("label", p.Label);
                        w.WriteBoolean("dashed", p.Dashed);
                        w.WriteStartArray("points");
                        foreach ((double x, double y) in p.Points)
                        {
                            w.WriteNumberValue(Math.Round(x, 1));
                            w.WriteNumberValue(Math.Round(y, 1));
                        }

                        w.WriteEndArray();
                        w.WriteEndObject();
                    }

                    w.WriteEndArray();
                    w.WriteStartArray("obstacles");
                    foreach (DashboardObstacle o in s.Obstacles)
                    {
                        w.WriteStartObject();
                        w.WriteString("name", o.Name);
                        w.WriteNumber("x", o.X);
                        w.WriteNumber("y", o.Y);
                        w.WriteNumber("radius", o.Radius);
                        w.WriteBoolean("present", o.Present);
                        w.WriteString("times", o.Times);
                        w.WriteEndObject();
                    }

                    w.WriteEndArray();
                }

                w.WriteStartArray("trail");
                foreach (TrailPoint p in t.Trail)
                {
                    w.WriteNumberValue(Math.Round(p.X));
                    w.WriteNumberValue(Math.Round(p.Y));
                }

                w.WriteEndArray();
                w.WriteEndObject();
            }

            w.WriteEndArray();
            w.WriteEndObject();
        }

        return buffer.WrittenSpan.ToArray();
    }

    /// <summary>Every request.</summary>
    private async Task HandleAsync(HttpContext context)
    {
        HttpRequest request = context.Request;
        HttpResponse response = context.Response;
        response.Headers.CacheControl = "no-store";
        response.Headers.XContentTypeOptions = "nosniff";
        response.Headers.ContentSecurityPolicy = "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'";
        if (!RequiresToken && !IsLoopbackHost(request.Host.Host))
        {
            await Json(response, StatusCodes.Status403Forbidden, false, "this dashboard serves loopback host names only").ConfigureAwait(false);
            return;
        }

        string path = request.Path.Value ?? "/";
        if (HttpMethods.IsPost(request.Method))
        {
            await HandleCommandAsync(context, path).ConfigureAwait(false);
            return;
        }

        if (!HttpMethods.IsGet(request.Method) && !HttpMethods.IsHead(request.Method))
        {
            response.StatusCode = StatusCodes.Status405MethodNotAllowed;
            return;
        }

        switch (path)
        {
            case "/":
            case "/index.html":
                await Resource(response, "index.html", "text/html; charset=utf-8").ConfigureAwait(false);
                return;
            case "/dashboard.js":
                await Resource(response, "dashboard.js", "text/javascript; charset=utf-8").ConfigureAwait(false);
                return;
            case "/dashboard.css":
                await Resource(response, "dashboard.css", "text/css; charset=utf-8").ConfigureAwait(false);
                return;
            case "/favicon.ico":
                response.StatusCode = StatusCodes.Status204NoContent;
                return;
            case "/api/state":
                await Bytes(response, Volatile.Read(ref _stateJson), "application/json").ConfigureAwait(false);
                return;
            case "/api/scene":
                await Bytes(response, Volatile.Read(ref _sceneJson), "application/json").ConfigureAwait(false);
                return;
            case "/api/events":
                await StreamAsync(context).ConfigureAwait(false);
                return;
            default:
                response.StatusCode = StatusCodes.Status404NotFound;
                return;
        }
    }

    private static bool IsLoopbackHost(string host) =>
        string.Equals(host, "localhost", StringComparison.OrdinalIgnoreCase)
        || (IPAddress.TryParse(host.Trim('[', ']'), out IPAddress? ip) && IPAddress.IsLoopback(ip));

    /// <summary><c>POST /api/vehicles/{id}/{command}</c>.</summary>
    private async Task HandleCommandAsync(HttpContext context, string path)
    {
        HttpRequest request = context.Request;
        HttpResponse response = context.Response;
        if (request.Headers["X-Clumsy-Request"] != "1")
        {
            await Json(response, StatusCodes.Status403Forbidden, false, "a control request needs the header X-Clumsy-Request: 1").ConfigureAwait(false);
            return;
        }

        if (RequiresToken && !TokenMatches(request.Headers["X-Clumsy-Token"].ToString()))
        {
            await Json(response, StatusCodes.Status403Forbidden, false, "a control request needs the token this dashboard printed at start (header X-Clumsy-Token)").ConfigureAwait(false);
            return;
        }

        string[] parts = path.Split('/', StringSplitOptions.RemoveEmptyEntries);
        if (parts.Length == 3 && parts[0] == "api" && parts[1] == "timeline")
        {
            await HandleTimelineAsync(context, parts[2]).ConfigureAwait(false);
            return;
        }

        DashboardCommand? command = parts.Length == 4 && parts[0] == "api" && parts[1] == "vehicles" ? parts[3] switch
        {
            "pause" => DashboardCommand.Pause,
            "resume" => DashboardCommand.Resume,
            "cancel" => DashboardCommand.Cancel,
            "estop" => DashboardCommand.EmergencyStop,
            _ => null,
        }
        : null;
        if (command is not DashboardCommand c)
        {
            await Json(response, StatusCodes.Status404NotFound, false, "no such command: POST /api/vehicles/{id}/{pause|resume|cancel|estop}").ConfigureAwait(false);
            return;
        }

        VehicleTracker? tracker;
        lock (_lock)
        {
            tracker = _trackers.FirstOrDefault(t => t.Vehicle.Id == parts[2]);
        }

        if (tracker is null)
        {
            await Json(response, StatusCodes.Status404NotFound, false, $"no vehicle '{parts[2]}' on this dashboard").ConfigureAwait(false);
            return;
        }

        DashboardCommandResult result;
        try
        {
            result = tracker.Vehicle.Execute(c);
        }
#pragma warning disable CA1031 // A vehicle that throws answers 500 with the message; the server goes on.
        catch (Exception ex)
#pragma warning restore CA1031
        {
            await Json(response, StatusCodes.Status500InternalServerError, false, $"{ex.GetType().Name}: {ex.Message}").ConfigureAwait(false);
            return;
        }

        tracker.LastResult = new CommandRecord(parts[3], result, Interlocked.Increment(ref _commands));
        await Json(response, result.Accepted ? StatusCodes.Status200OK : StatusCodes.Status409Conflict, result.Accepted, result.Message).ConfigureAwait(false);
    }

    /// <summary><c>POST /api/timeline/{play|pause|seek}</c> (<c>seek?t=SECONDS</c>); a seek starts the trails afresh.</summary>
    private async Task HandleTimelineAsync(HttpContext context, string verb)
    {
        if (Volatile.Read(ref _timeline) is not { } timeline)
        {
            await Json(context.Response, StatusCodes.Status404NotFound, false, "no timeline on this dashboard (only a replay has one)").ConfigureAwait(false);
            return;
        }

        switch (verb)
        {
            case "play":
                timeline.Play();
                break;
            case "pause":
                timeline.Pause();
                break;
            case "seek" when double.TryParse(context.Request.Query["t"].ToString(), NumberStyles.Float, CultureInfo.InvariantCulture, out double t) && double.IsFinite(t):
                timeline.Seek(TimeSpan.FromSeconds(Math.Clamp(t, 0, timeline.Duration.TotalSeconds)));
                lock (_lock)
                {
                    foreach (VehicleTracker tracker in _trackers)
                    {
                        tracker.ResetTrail();
                    }

                    _sceneVersion++; // the page takes the (new) trails from the scene
                }

                break;
            default:
                await Json(context.Response, StatusCodes.Status404NotFound, false, "POST /api/timeline/{play|pause|seek?t=SECONDS}").ConfigureAwait(false);
                return;
        }

        await Json(context.Response, StatusCodes.Status200OK, true, Invariant($"at {timeline.Position.TotalSeconds:0.0} s of {timeline.Duration.TotalSeconds:0.0} s{(timeline.Playing ? ", playing" : string.Empty)}")).ConfigureAwait(false);
    }

    private bool TokenMatches(string given)
    {
        byte[] bytes = Encoding.UTF8.GetBytes(given);
        return bytes.Length == _token.Length && CryptographicOperations.FixedTimeEquals(bytes, _token);
    }

    /// <summary><c>GET /api/events</c>: the scene, then every update, until the client goes or the server stops.</summary>
    private async Task StreamAsync(HttpContext context)
    {
        HttpResponse response = context.Response;
        response.ContentType = "text/event-stream";
        response.Headers.CacheControl = "no-cache, no-store";
        context.Features.Get<IHttpResponseBodyFeature>()?.DisableBuffering();
        var subscriber = new Subscriber(Channel.CreateBounded<byte[]>(new BoundedChannelOptions(256)
        {
            FullMode = BoundedChannelFullMode.DropOldest,
            SingleReader = true,
            SingleWriter = true,
        }));
        lock (_lock)
        {
            if (Volatile.Read(ref _disposed) != 0)
            {
                return;
            }

            _subscribers = [.. _subscribers, subscriber];
        }

        try
        {
            CancellationToken aborted = context.RequestAborted;
            await response.Body.WriteAsync("retry: 1000\n\n"u8.ToArray(), aborted).ConfigureAwait(false);
            await response.Body.WriteAsync(Event("scene", Volatile.Read(ref _sceneJson)), aborted).ConfigureAwait(false);
            await response.Body.WriteAsync(Event("state", Volatile.Read(ref _stateJson)), aborted).ConfigureAwait(false);
            await response.Body.FlushAsync(aborted).ConfigureAwait(false);
            ChannelReader<byte[]> reader = subscriber.Channel.Reader;
            while (true)
            {
                using var idle = CancellationTokenSource.CreateLinkedTokenSource(aborted);
                idle.CancelAfter(TimeSpan.FromSeconds(15));
                bool more;
                try
                {
                    more = await reader.WaitToReadAsync(idle.Token).ConfigureAwait(false);
                }
                catch (OperationCanceledException) when (!aborted.IsCancellationRequested)
                {
                    await response.Body.WriteAsync(s_keepAlive, aborted).ConfigureAwait(false); // no update for a while (a virtual clock standing still)
                    await response.Body.FlushAsync(aborted).ConfigureAwait(false);
                    continue;
                }

                if (!more)
                {
                    return; // the server is stopping
                }

                while (reader.TryRead(out byte[]? message))
                {
                    await response.Body.WriteAsync(message, aborted).ConfigureAwait(false);
                }

                await response.Body.FlushAsync(aborted).ConfigureAwait(false);
            }
        }
        catch (OperationCanceledException)
        {
            // The client went away.
        }
        catch (IOException)
        {
            // The connection broke.
        }
        finally
        {
            lock (_lock)
            {
                _subscribers = [.. _subscribers.Where(s => !ReferenceEquals(s, subscriber))];
            }
        }
    }

    private static async Task Resource(HttpResponse response, string name, string contentType)
    {
        Stream? stream = Assembly.GetExecutingAssembly().GetManifestResourceStream("Clumsy.Dashboard.wwwroot." + name);
        if (stream is null)
        {
            response.StatusCode = StatusCodes.Status404NotFound;
            return;
        }

        await using (stream.ConfigureAwait(false))
        {
            response.ContentType = contentType;
            response.ContentLength = stream.Length;
            await stream.CopyToAsync(response.Body).ConfigureAwait(false);
        }
    }

    private static async Task Bytes(HttpResponse response, byte[] body, string contentType)
    {
        response.ContentType = contentType;
        response.ContentLength = body.Length;
        await response.Body.WriteAsync(body).ConfigureAwait(false);
    }

    private static async Task Json(HttpResponse response, int status, bool ok, string message)
    {
        var buffer = new ArrayBufferWriter<byte>(256);
        using (var w = new Utf8JsonWriter(buffer, s_json))
        {
            w.WriteStartObject();
            w.WriteBoolean("ok", ok);
            w.WriteString("message", message);
            w.WriteEndObject();
        }

        response.StatusCode = status;
        await Bytes(response, buffer.WrittenSpan.ToArray(), "application/json").ConfigureAwait(false);
    }

    private sealed record Subscriber(Channel<byte[]> Channel);

    /// <summary>A host lifetime that leaves the process's signals alone: the server starts and stops when told.</summary>
    private sealed class QuietLifetime : IHostLifetime
    {
        public Task WaitForStartAsync(CancellationToken cancellationToken) => Task.CompletedTask;

        public Task StopAsync(CancellationToken cancellationToken) => Task.CompletedTask;
    }

    /// <summary>Formats a number the way the page's JSON does (invariant), for messages.</summary>
    internal static string Invariant(FormattableString s) => s.ToString(CultureInfo.InvariantCulture);
}
