using System.Buffers;
using System.Net.Security;
using System.Security.Authentication;
using System.Security.Cryptography.X509Certificates;
using MQTTnet;
using MQTTnet.Adapter;
using MQTTnet.Protocol;

namespace Clumsy.Vda5050;

/// <summary>
/// Connects one <see cref="Vda5050Vehicle"/> to an MQTT broker with its own MQTT client (and so
/// its own last will): topics <c>interfaceName/majorVersion/manufacturer/serialNumber/topic</c>;
/// subscribes <c>order</c> and <c>instantActions</c>; publishes <c>state</c> on every change
/// (changes that come together are merged into one message) and at least every
/// <see cref="Vda5050MqttOptions.StateInterval"/>, <c>visualization</c> every
/// <see cref="Vda5050MqttOptions.VisualizationInterval"/>, <c>factsheet</c> retained, and
/// <c>connection</c> with QoS 1, retained: ONLINE after connecting, OFFLINE before a clean
/// disconnect, CONNECTIONBROKEN as the last will (§6.14). Other topics use QoS 0 (§6.2).
/// </summary>
/// <remarks>
/// <para>Headers are stamped here (<see cref="HeaderStamper"/>): headerId counted per topic,
/// timestamps in UTC that never go backwards, the configured protocol version.</para>
/// <para>A lost broker is reconnected with backoff (<see cref="Vda5050MqttOptions.ReconnectDelayMin"/>
/// doubling up to <see cref="Vda5050MqttOptions.ReconnectDelayMax"/>): the will is set again, ONLINE
/// published again, the topics subscribed again.</para>
/// <para><b>TLS</b> (<see cref="Vda5050MqttOptions.UseTls"/>): the broker's certificate is checked as
/// the platform checks it (chain to a trusted root, name matching <see cref="Vda5050MqttOptions.Host"/>),
/// with the CA of <see cref="Vda5050MqttOptions.CaCertificateFile"/> as the only root when one is given.
/// A certificate that fails is refused, never accepted anyway; <see cref="StartAsync"/> then throws an
/// <see cref="AuthenticationException"/> that says why. No message or exception of this client holds
/// the password.</para>
/// <para><b>Threads.</b> <see cref="StartAsync"/> and <see cref="DisposeAsync"/> once each, from
/// any thread. Messages are handed to the vehicle on MQTTnet's receive thread, which then publishes
/// the state that answers them; every other state and the visualization go out from background tasks,
/// so the vehicle's threads never wait for the network. State messages go out one at a time, in
/// headerId order.</para>
/// </remarks>
public sealed class Vda5050MqttClient : IAsyncDisposable
{
    private readonly Vda5050Vehicle _vehicle;
    private readonly IMqttClient _client;
    private readonly HeaderStamper _stamper;

    /// <summary>The headerId of the will the broker holds for the current connection, or -1 (none, or given up by an orderly OFFLINE).</summary>
    private long _armedWillId = -1;
    private readonly SemaphoreSlim _stateDirty = new(0, 1);

    /// <summary>One state message at a time, so that headerIds go out in order from either path (the loop, or the answer to a message).</summary>
    private readonly SemaphoreSlim _statePublish = new(1, 1);
    private readonly CancellationTokenSource _stop = new();
    private readonly X509Certificate2Collection? _trustChain;
    private volatile string? _certificateProblem;
    private Task _publisher = Task.CompletedTask;
    private Task _visualizer = Task.CompletedTask;
    private Task _reconnect = Task.CompletedTask;
    private int _reconnecting;
    private long _disconnects;
    private int _started;
    private int _disposed;
    private long _publishFailures;

    /// <summary>Creates the client; nothing is connected until <see cref="StartAsync"/>.</summary>
    /// <param name="vehicle">The vehicle.</param>
    /// <param name="options">The broker and topics.</param>
    /// <exception cref="ArgumentException">An option is out of range, or the CA certificate file is
    /// missing, unreadable or holds no certificate (the message names the file).</exception>
    public Vda5050MqttClient(Vda5050Vehicle vehicle, Vda5050MqttOptions options)
    {
        ArgumentNullException.ThrowIfNull(vehicle);
        ArgumentNullException.ThrowIfNull(options);
        options.ThrowIfInvalid();
        _trustChain = options.LoadCaCertificates();
        _vehicle = vehicle;
        Options = options;
        _stamper = new HeaderStamper(vehicle.Options.Manufacturer, vehicle.Options.SerialNumber, options.ProtocolVersion);
        _client = new MqttClientFactory().CreateMqttClient();
        _client.ApplicationMessageReceivedAsync += OnMessage;
    }

    /// <summary>The broker and topics.</summary>
    public Vda5050MqttOptions Options { get; }

    /// <summary>How many state or visualization messages could not be published.</summary>
    public long PublishFailures => Interlocked.Read(ref _publishFailures);

    /// <summary>How many times the connection to the broker was lost (and a reconnect begun).</summary>
    public long Disconnects => Interlocked.Read(ref _disconnects);

    /// <summary>The MQTT client identifier this vehicle connects with: <see cref="Vda5050MqttOptions.ClientId"/>, or <c>manufacturer-serialNumber</c>.</summary>
    public string ClientId => Options.ClientId ?? $"{_vehicle.Options.Manufacturer}-{_vehicle.Options.SerialNumber}";

    /// <summary>Whether the MQTT client is connected now.</summary>
    public bool IsConnected => _client.IsConnected;

    /// <summary>The full topic of one of this vehicle's topics.</summary>
    /// <param name="topic">The last level, e.g. <c>state</c>.</param>
    /// <returns>e.g. <c>uagv/v2/Clumsy/sim1/state</c>.</returns>
    public string Topic(string topic) =>
        $"{Options.InterfaceName}/{Options.MajorVersion}/{_vehicle.Options.Manufacturer}/{_vehicle.Options.SerialNumber}/{topic}";

    /// <summary>Connects (with the CONNECTIONBROKEN will), subscribes, publishes ONLINE and the factsheet, publishes the state, and starts publishing.</summary>
    /// <param name="cancellationToken">Abandons the connection attempt.</param>
    /// <returns>When connected and subscribed.</returns>
    /// <exception cref="InvalidOperationException">Started before.</exception>
    /// <exception cref="MqttConnectingFailedException">The broker refused the connection (e.g. a wrong user name or password); the message says which refusal, never the credentials.</exception>
    /// <exception cref="AuthenticationException">TLS: the broker's certificate was refused; the message says why
    /// (e.g. an untrusted root: give the private CA with <see cref="Vda5050MqttOptions.CaCertificateFile"/>).</exception>
    public async Task StartAsync(CancellationToken cancellationToken = default)
    {
        if (Interlocked.Exchange(ref _started, 1) != 0)
        {
            throw new InvalidOperationException("The MQTT client was started already.");
        }

        await ConnectOnceAsync(cancellationToken).ConfigureAwait(false);
        _client.DisconnectedAsync += OnDisconnected;
        _vehicle.StateChanged += OnStateChanged;
        _vehicle.FactsheetRequested += OnFactsheetRequested;
        _publisher = Task.Run(PublishStates, CancellationToken.None);
        _visualizer = Task.Run(PublishVisualization, CancellationToken.None);
    }

    /// <summary>
    /// One connection. The connection topic's headerIds go up by 1 with each message the subscribers
    /// get (§6.4), whichever way the connection ends: ONLINE is stamped before connecting, and the will
    /// after it with the next id, which is not counted; an orderly OFFLINE takes that id instead, and
    /// after a broken connection (the broker sent the will) the next connection counts it as sent. A
    /// failed attempt gives its ONLINE's id back. Then the subscriptions (a clean session has none;
    /// made first, so that a master that sees ONLINE can send an order at once), ONLINE, the factsheet
    /// and a fresh state.
    /// </summary>
    private async Task ConnectOnceAsync(CancellationToken ct)
    {
        if (Interlocked.Exchange(ref _armedWillId, -1) is long sent and >= 0)
        {
            _stamper.SkipPast("connection", sent); // the last connection broke: the broker sent its will
        }

        Connection online = _stamper.Stamp(new Connection { ConnectionState = ConnectionState.Online }, "connection");
        Connection will = _stamper.StampUncounted(new Connection { ConnectionState = ConnectionState.ConnectionBroken }, "connection");
        try
        {
            await ConnectAndSubscribeAsync(will, ct).ConfigureAwait(false);
        }
        catch
        {
            _stamper.Uncount("connection", online.HeaderId); // never sent
            throw;
        }

        Volatile.Write(ref _armedWillId, will.HeaderId); // the broker holds this will now
        await PublishStamped("connection", online, MqttQualityOfServiceLevel.AtLeastOnce, retain: true, ct).ConfigureAwait(false);
        await Publish("factsheet", _vehicle.GetFactsheet(), MqttQualityOfServiceLevel.AtMostOnce, retain: true, ct).ConfigureAwait(false);
        OnStateChanged(this, null);
    }

    /// <summary>
    /// The size this client gives its socket's receive and send buffers, bytes. MQTTnet sets both to
    /// its <see cref="MqttClientTcpOptions.BufferSize"/>, 8 KiB unless told, and on Linux a buffer set
    /// by the program is no longer grown by the kernel. A client with that default that receives a
    /// burst can stall for seconds: measured, the fleet benchmark's master got states up to 6.6 s after
    /// mosquitto had sent them on (a 275 KB send queue draining at ~6 KB per 200 ms, while another
    /// subscriber had them within 2 ms), and a test's master got 145 of 300 states in 60 s in one of two
    /// runs. A vehicle receives orders and instant actions the same way. 1 MiB (the kernel caps it at
    /// its <c>rmem_max</c>/<c>wmem_max</c>).
    /// </summary>
    internal const int SocketBufferSize = 1 << 20;

    /// <summary>The MQTT options of a connection with <paramref name="will"/> as its last will (TLS and credentials as configured).</summary>
    internal MqttClientOptions ConnectOptions(Connection will)
    {
        MqttClientOptionsBuilder b = new MqttClientOptionsBuilder()
            .WithTcpServer(Options.Host, Options.Port)
            .WithClientId(ClientId)
            .WithCleanSession(true)
            .WithWillTopic(Topic("connection"))
            .WithWillPayload(Vda5050Json.SerializeToUtf8(will))
            .WithWillQualityOfServiceLevel(MqttQualityOfServiceLevel.AtLeastOnce)
            .WithWillRetain(true);
        if (Options.Username is not null)
        {
            b = b.WithCredentials(Options.Username, Options.Password);
        }

        if (Options.UseTls)
        {
            b = b.WithTlsOptions(o =>
            {
                o.UseTls().WithTargetHost(Options.Host).WithCertificateValidationHandler(ValidateBrokerCertificate);
                if (!Options.CheckCertificateRevocation)
                {
                    o.WithRevocationMode(X509RevocationMode.NoCheck);
                }

                if (_trustChain is not null)
                {
                    // MQTTnet makes these the custom roots of the chain policy (X509ChainTrustMode.CustomRootTrust).
                    o.WithTrustChain(_trustChain);
                }
            });
        }

        MqttClientOptions options = b.Build();
        ((MqttClientTcpOptions)options.ChannelOptions).BufferSize = SocketBufferSize;
        return options;
    }

    /// <summary>Connects with <paramref name="will"/> as the last will and subscribes to the vehicle's two topics.</summary>
    private async Task ConnectAndSubscribeAsync(Connection will, CancellationToken ct)
    {
        _certificateProblem = null;
        MqttClientConnectResult result;
        try
        {
            result = await _client.ConnectAsync(ConnectOptions(will), ct).ConfigureAwait(false);
        }
        catch (Exception e) when (_certificateProblem is { } problem && e is not OperationCanceledException)
        {
            string advice = Options.CaCertificateFile is { } ca
                ? $"It must chain to the CA in '{ca}' and name the host '{Options.Host}'."
                : "If the broker's certificate comes from a private CA, give that CA's certificate (PEM) with Vda5050MqttOptions.CaCertificateFile (--ca FILE).";
            throw new AuthenticationException($"TLS to the broker {Options.Host}:{Options.Port} failed: its certificate is not trusted: {problem}. {advice}", e);
        }

        if (result.ResultCode != MqttClientConnectResultCode.Success)
        {
            // MQTTnet 5 returns a refusal instead of throwing; subscribing next would only say "not connected".
            // Neither the user name nor the password goes into the message.
            string reason = string.IsNullOrEmpty(result.ReasonString) ? "" : $" ({result.ReasonString})";
            string hint = result.ResultCode is MqttClientConnectResultCode.BadUserNameOrPassword or MqttClientConnectResultCode.NotAuthorized
                ? Options.Username is null
                    ? " It wants a user name and password: mqtts://user:password@host:port."
                    : " Check the user name and password given for it."
                : "";
            throw new MqttConnectingFailedException($"The broker {Options.Host}:{Options.Port} refused the connection of client '{ClientId}': {result.ResultCode}{reason}.{hint}", null);
        }

        MqttClientSubscribeOptions subscribe = new MqttClientSubscribeOptionsBuilder()
            .WithTopicFilter(f => f.WithTopic(Topic(Vda5050Json.OrderTopic)).WithAtMostOnceQoS())
            .WithTopicFilter(f => f.WithTopic(Topic(Vda5050Json.InstantActionsTopic)).WithAtMostOnceQoS())
            .Build();
        await _client.SubscribeAsync(subscribe, ct).ConfigureAwait(false);
    }

    /// <summary>
    /// The platform's verdict, unchanged (so validation stays what it is; the CA file, when given,
    /// is already the chain's only root): a certificate with any error is refused. Only the reason
    /// is kept, for the exception <see cref="ConnectOnceAsync"/> throws.
    /// </summary>
    private bool ValidateBrokerCertificate(MqttClientCertificateValidationEventArgs e)
    {
        if (e.SslPolicyErrors == SslPolicyErrors.None)
        {
            return true;
        }

        var reasons = new List<string>();
        if (e.SslPolicyErrors.HasFlag(SslPolicyErrors.RemoteCertificateNotAvailable))
        {
            reasons.Add("the broker sent no certificate");
        }

        if (e.SslPolicyErrors.HasFlag(SslPolicyErrors.RemoteCertificateNameMismatch))
        {
            reasons.Add($"it is not issued for the host '{Options.Host}'");
        }

        if (e.SslPolicyErrors.HasFlag(SslPolicyErrors.RemoteCertificateChainErrors))
        {
            // An untrusted chain also has no revocation data: name what is wrong first, revocation only when it is all.
            X509ChainStatus[] status = e.Chain?.ChainStatus.Where(c => c.Status != X509ChainStatusFlags.NoError).ToArray() ?? [];
            X509ChainStatus[] main = status.Where(c => c.Status is not (X509ChainStatusFlags.RevocationStatusUnknown or X509ChainStatusFlags.OfflineRevocation)).ToArray();
            IEnumerable<string> shown = (main.Length > 0 ? main : status).Select(c => $"{c.Status} ({c.StatusInformation.Trim()})");
            reasons.Add($"its chain is not valid: {string.Join(", ", shown.DefaultIfEmpty("no detail"))}");
            if (main.Length == 0 && status.Length > 0)
            {
                reasons.Add("no revocation list (CRL) of the chain could be read; a private CA that publishes none needs Vda5050MqttOptions.CheckCertificateRevocation = false");
            }
        }

        string subject = e.Certificate is { } c ? $" (subject '{c.Subject}', issuer '{c.Issuer}')" : "";
        _certificateProblem = string.Join("; ", reasons) + subject;
        return false;
    }

    /// <summary>
    /// The broker went away (not a disconnect of ours): reconnect with backoff until it is back
    /// or the client is disposed. What the vehicle published meanwhile is not kept: after the
    /// reconnect the current state goes out, so nothing old arrives out of order. The vehicle itself
    /// goes on with its order and stops at its last released node, as always.
    /// </summary>
    private Task OnDisconnected(MqttClientDisconnectedEventArgs e)
    {
        if (Volatile.Read(ref _disposed) != 0 || Interlocked.Exchange(ref _reconnecting, 1) != 0)
        {
            return Task.CompletedTask;
        }

        Interlocked.Increment(ref _disconnects);
        _reconnect = Task.Run(async () =>
        {
            CancellationToken ct = _stop.Token;
            TimeSpan delay = Options.ReconnectDelayMin;
            try
            {
                while (!ct.IsCancellationRequested && !_client.IsConnected)
                {
                    await Task.Delay(delay, ct).ConfigureAwait(false);
                    try
                    {
                        await ConnectOnceAsync(ct).ConfigureAwait(false);
                    }
                    catch (OperationCanceledException) when (ct.IsCancellationRequested)
                    {
                        throw;
                    }
#pragma warning disable CA1031 // the broker is still away: try again later
                    catch (Exception)
#pragma warning restore CA1031
                    {
                        delay = TimeSpan.FromTicks(Math.Min(delay.Ticks * 2, Options.ReconnectDelayMax.Ticks));
                    }
                }
            }
            catch (OperationCanceledException) when (ct.IsCancellationRequested)
            {
            }
            finally
            {
                Volatile.Write(ref _reconnecting, 0);
            }
        }, CancellationToken.None);
        return Task.CompletedTask;
    }

    /// <summary>Publishes OFFLINE (retained) and disconnects cleanly, so the broker does not send the will.</summary>
    /// <remarks>
    /// When this returns, the DISCONNECT has been written to the socket, not necessarily read by
    /// the broker: a broker that closes this connection before it reads the DISCONNECT (e.g. one
    /// being stopped) takes the disconnect for a broken one and sends the will. Whoever stops
    /// the broker waits until it has seen this client go (see the fleet host).
    /// </remarks>
    /// <returns>When disconnected.</returns>
    public async ValueTask DisposeAsync()
    {
        if (Interlocked.Exchange(ref _disposed, 1) != 0)
        {
            return;
        }

        _vehicle.StateChanged -= OnStateChanged;
        _vehicle.FactsheetRequested -= OnFactsheetRequested;
        _client.DisconnectedAsync -= OnDisconnected;
        await _stop.CancelAsync().ConfigureAwait(false);
        await Task.WhenAll(_publisher, _visualizer, _reconnect).ConfigureAwait(false);
        if (_client.IsConnected)
        {
            using var timeout = new CancellationTokenSource(TimeSpan.FromSeconds(5));
            Volatile.Write(ref _armedWillId, -1); // an orderly end: OFFLINE takes the will's headerId
            await PublishConnection(ConnectionState.Offline, timeout.Token).ConfigureAwait(false);
            await _client.DisconnectAsync(new MqttClientDisconnectOptionsBuilder().WithReason(MqttClientDisconnectOptionsReason.NormalDisconnection).Build(), timeout.Token).ConfigureAwait(false);
        }

        _client.Dispose();
        _stop.Dispose();
        _stateDirty.Dispose();
        _statePublish.Dispose();
        foreach (X509Certificate2 c in _trustChain ?? [])
        {
            c.Dispose();
        }
    }

    private Task PublishConnection(ConnectionState state, CancellationToken ct) =>
        Publish("connection", new Connection { ConnectionState = state }, MqttQualityOfServiceLevel.AtLeastOnce, retain: true, ct);

    private Task Publish(string topic, Vda5050Message message, MqttQualityOfServiceLevel qos, bool retain, CancellationToken ct) =>
        PublishStamped(topic, _stamper.Stamp(message, topic), qos, retain, ct);

    private async Task PublishStamped(string topic, Vda5050Message message, MqttQualityOfServiceLevel qos, bool retain, CancellationToken ct)
    {
        byte[] payload = Vda5050Json.SerializeToUtf8(message);
        MqttApplicationMessage m = new MqttApplicationMessageBuilder()
            .WithTopic(Topic(topic))
            .WithPayload(payload)
            .WithQualityOfServiceLevel(qos)
            .WithRetainFlag(retain)
            .Build();
        await _client.PublishAsync(m, ct).ConfigureAwait(false);
    }

    /// <summary>Publishes from a background loop: a failure (the broker went away) is counted, and the loop goes on.</summary>
    private async Task PublishInLoop(string topic, Vda5050Message message, CancellationToken ct)
    {
        try
        {
            await Publish(topic, message, MqttQualityOfServiceLevel.AtMostOnce, retain: false, ct).ConfigureAwait(false);
        }
        catch (OperationCanceledException) when (ct.IsCancellationRequested)
        {
            throw;
        }
#pragma warning disable CA1031 // any failure of the transport; the loop must survive it
        catch (Exception)
#pragma warning restore CA1031
        {
            Interlocked.Increment(ref _publishFailures);
        }
    }

    private async Task OnMessage(MqttApplicationMessageReceivedEventArgs e)
    {
        string topic = e.ApplicationMessage.Topic;
        byte[] payload = e.ApplicationMessage.Payload.ToArray();
        if (topic == Topic(Vda5050Json.OrderTopic))
        {
            _vehicle.ReceiveOrder(payload);
        }
        else if (topic == Topic(Vda5050Json.InstantActionsTopic))
        {
            _vehicle.ReceiveInstantActions(payload);
        }
        else
        {
            return;
        }

        // The state the master waits for (its order taken or refused, the state it asked for) goes out
        // here, on the thread that read the message, before the next one is read: a hop to the
        // publishing loop queued it behind every other vehicle's work when a master sent a whole fleet
        // its orders at once. (A QoS 0 publish waits for no acknowledgement, so this cannot block the
        // receiving it runs on.)
        await PublishStateAsync(_stop.Token).ConfigureAwait(false);
    }

    /// <summary>Publishes the state now (taking a pending "changed" mark with it: this state has the change), one at a time.</summary>
    private async Task PublishStateAsync(CancellationToken ct)
    {
        try
        {
            await _statePublish.WaitAsync(ct).ConfigureAwait(false);
        }
        catch (Exception ex) when (ex is OperationCanceledException or ObjectDisposedException)
        {
            return; // disposing
        }

        try
        {
            if (_client.IsConnected)
            {
                _ = _stateDirty.Wait(0, CancellationToken.None);
                await PublishInLoop("state", _vehicle.GetState(), ct).ConfigureAwait(false);
            }
        }
        catch (OperationCanceledException) when (ct.IsCancellationRequested)
        {
            // disposing
        }
        catch (ObjectDisposedException)
        {
            // disposing
        }
        finally
        {
            _statePublish.Release();
        }
    }

    /// <summary>factsheetRequest: the factsheet goes out again (retained), off the receiving thread.</summary>
    private void OnFactsheetRequested(object? sender, EventArgs e)
    {
        CancellationToken ct = _stop.Token;
        _ = Task.Run(
            async () =>
            {
                try
                {
                    await Publish("factsheet", _vehicle.GetFactsheet(), MqttQualityOfServiceLevel.AtMostOnce, retain: true, ct).ConfigureAwait(false);
                }
#pragma warning disable CA1031 // the broker went away: counted like every failed publish
                catch (Exception)
#pragma warning restore CA1031
                {
                    Interlocked.Increment(ref _publishFailures);
                }
            },
            CancellationToken.None);
    }

    /// <summary>Called on the vehicle's threads: only marks the state dirty.</summary>
    private void OnStateChanged(object? sender, StateChangedEventArgs? e)
    {
        try
        {
            _stateDirty.Release();
        }
        catch (SemaphoreFullException)
        {
            // already marked: the changes are merged into one state message
        }
        catch (ObjectDisposedException)
        {
            // disposing
        }
    }

    /// <summary>Publishes the state when it changed, and at least every StateInterval.</summary>
    private async Task PublishStates()
    {
        CancellationToken ct = _stop.Token;
        try
        {
            await PublishStateAsync(ct).ConfigureAwait(false);
            while (!ct.IsCancellationRequested)
            {
                await _stateDirty.WaitAsync(Options.StateInterval, ct).ConfigureAwait(false);
                await PublishStateAsync(ct).ConfigureAwait(false);
            }
        }
        catch (OperationCanceledException) when (ct.IsCancellationRequested)
        {
        }
    }

    private async Task PublishVisualization()
    {
        CancellationToken ct = _stop.Token;
#pragma warning disable RS0030 // a message a second to the broker, not a control loop: a timer's coarseness does no harm here
        using var timer = new PeriodicTimer(Options.VisualizationInterval);
        try
        {
            while (await timer.WaitForNextTickAsync(ct).ConfigureAwait(false))
            {
                if (_client.IsConnected)
                {
                    State s = _vehicle.GetState();
                    await PublishInLoop("visualization", new Visualization { AgvPosition = s.AgvPosition, Velocity = s.Velocity }, ct).ConfigureAwait(false);
                }
            }
        }
#pragma warning restore RS0030
        catch (OperationCanceledException) when (ct.IsCancellationRequested)
        {
        }
    }
}
