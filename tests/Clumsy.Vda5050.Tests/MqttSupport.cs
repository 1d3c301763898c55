using System.Buffers;
using System.Collections.Concurrent;
using System.Net;
using System.Net.Sockets;
using System.Text;
using MQTTnet;
using MQTTnet.Protocol;
using MQTTnet.Server;

namespace Clumsy.Vda5050.Tests;

/// <summary>An in-process MQTTnet broker on 127.0.0.1 and a free port.</summary>
internal sealed class TestBroker : IAsyncDisposable
{
    private readonly MqttServer _server;

    private TestBroker(MqttServer server, int port)
    {
        _server = server;
        Port = port;
    }

    public int Port { get; }

    public static async Task<TestBroker> StartAsync()
    {
        int port = FreePort();
        MqttServer server = new MqttServerFactory().CreateMqttServer(new MqttServerOptionsBuilder()
            .WithDefaultEndpoint()
            .WithDefaultEndpointBoundIPAddress(IPAddress.Loopback)
            .WithDefaultEndpointPort(port)
            .Build());
        await server.StartAsync();
        return new TestBroker(server, port);
    }

    public static int FreePort()
    {
        using var l = new TcpListener(IPAddress.Loopback, 0);
        l.Start();
        return ((IPEndPoint)l.LocalEndpoint).Port;
    }

    public async ValueTask DisposeAsync()
    {
        await _server.StopAsync();
        _server.Dispose();
    }
}

/// <summary>A message seen by an observer.</summary>
internal sealed record Seen(string Topic, string Payload, bool Retain, MqttQualityOfServiceLevel Qos)
{
    public string Last => Topic[(Topic.LastIndexOf('/') + 1)..];
}

/// <summary>An MQTT client that plays master control: records everything under a prefix, publishes orders.</summary>
internal sealed class Observer : IAsyncDisposable
{
    private readonly IMqttClient _client = new MqttClientFactory().CreateMqttClient();
    private readonly ConcurrentQueue<Seen> _seen = new();

    public IReadOnlyList<Seen> Seen => [.. _seen];

    /// <summary>Connects to 127.0.0.1:<paramref name="port"/>, with socket buffers as large as a vehicle's (MQTTnet's 8 KiB would hold up a large state).</summary>
    public static Task<Observer> ConnectAsync(int port, string filter)
    {
        MqttClientOptions options = new MqttClientOptionsBuilder().WithTcpServer("127.0.0.1", port).WithClientId($"observer-{Guid.NewGuid():N}").Build();
        ((MqttClientTcpOptions)options.ChannelOptions).BufferSize = Vda5050MqttClient.SocketBufferSize;
        return ConnectAsync(options, filter);
    }

    /// <summary>Connects with the given options (e.g. TLS and credentials) and subscribes to <paramref name="filter"/>.</summary>
    public static async Task<Observer> ConnectAsync(MqttClientOptions options, string filter)
    {
        var o = new Observer();
        o._client.ApplicationMessageReceivedAsync += e =>
        {
            o._seen.Enqueue(new Seen(e.ApplicationMessage.Topic, Encoding.UTF8.GetString(e.ApplicationMessage.Payload.ToArray()), e.ApplicationMessage.Retain, e.ApplicationMessage.QualityOfServiceLevel));
            return Task.CompletedTask;
        };
        await o._client.ConnectAsync(options);
        await o._client.SubscribeAsync(new MqttClientSubscribeOptionsBuilder().WithTopicFilter(f => f.WithTopic(filter).WithAtLeastOnceQoS()).Build());
        return o;
    }

    public Task PublishAsync(string topic, string json) =>
        _client.PublishAsync(new MqttApplicationMessageBuilder().WithTopic(topic).WithPayload(Encoding.UTF8.GetBytes(json)).Build());

    /// <summary>Waits (real time) until a message matches; returns it.</summary>
    public async Task<Seen> WaitFor(Func<Seen, bool> match, double seconds = 20)
    {
        DateTime end = DateTime.UtcNow.AddSeconds(seconds);
        while (true)
        {
            Seen? s = _seen.FirstOrDefault(match);
            if (s is not null)
            {
                return s;
            }

            Assert.True(DateTime.UtcNow < end, $"no matching message within {seconds} s; the last of each topic: {string.Join(" | ", _seen.GroupBy(x => x.Topic).Select(g => $"{g.Key}: {g.Last().Payload}"))}");
            await Task.Delay(20);
        }
    }

    public async ValueTask DisposeAsync()
    {
        if (_client.IsConnected)
        {
            try
            {
                await _client.DisconnectAsync();
            }
            catch (MQTTnet.Exceptions.MqttCommunicationException)
            {
                // the broker is gone already (the fleet command stops its embedded one)
            }
        }

        _client.Dispose();
    }
}

/// <summary>A loopback TCP proxy whose connections can be cut, as a pulled cable or a killed process would.</summary>
internal sealed class CuttableProxy : IDisposable
{
    private readonly TcpListener _listener;
    private readonly int _target;
    private readonly ConcurrentBag<TcpClient> _sockets = [];
    private readonly CancellationTokenSource _cts = new();

    public CuttableProxy(int targetPort)
    {
        _target = targetPort;
        _listener = new TcpListener(IPAddress.Loopback, 0);
        _listener.Start();
        Port = ((IPEndPoint)_listener.LocalEndpoint).Port;
        _ = Task.Run(AcceptLoop);
    }

    public int Port { get; }

    /// <summary>Closes every connection at once, with a reset.</summary>
    public void Cut()
    {
        foreach (TcpClient s in _sockets)
        {
            try
            {
                if (s.Client is { Connected: true } socket)
                {
                    socket.LingerState = new LingerOption(true, 0);
                }
            }
            catch (ObjectDisposedException)
            {
            }

            s.Dispose();
        }
    }

    public void Dispose()
    {
        _cts.Cancel();
        _listener.Stop();
        Cut();
        _cts.Dispose();
    }

    private async Task AcceptLoop()
    {
        try
        {
            while (!_cts.IsCancellationRequested)
            {
                TcpClient inbound = await _listener.AcceptTcpClientAsync(_cts.Token);
                var outbound = new TcpClient();
                await outbound.ConnectAsync(IPAddress.Loopback, _target, _cts.Token);
                _sockets.Add(inbound);
                _sockets.Add(outbound);
                _ = Pump(inbound, outbound);
                _ = Pump(outbound, inbound);
            }
        }
        catch (Exception e) when (e is OperationCanceledException or ObjectDisposedException or SocketException)
        {
        }
    }

    private async Task Pump(TcpClient from, TcpClient to)
    {
        byte[] buffer = new byte[8192];
        try
        {
            while (true)
            {
                int n = await from.GetStream().ReadAsync(buffer, _cts.Token);
                if (n == 0)
                {
                    break;
                }

                await to.GetStream().WriteAsync(buffer.AsMemory(0, n), _cts.Token);
            }
        }
        catch (Exception e) when (e is IOException or ObjectDisposedException or OperationCanceledException or InvalidOperationException or SocketException)
        {
        }
        finally
        {
            from.Dispose();
            to.Dispose();
        }
    }
}
